//! Strokes as triangles (`shaders/render.wgsl`): one instance per polyline segment,
//! expanded on the device into a quad and shaded by its distance to the segment.

use wgpu::util::DeviceExt;

use super::draw::Draw;
use super::view::{PALETTE, ViewStyle};
use crate::error::Result;
use crate::gpu::pipelines::layout_entry;

/// The triangles' shader: vertex stages `vs_xy` (dims 2 to 4) and `vs_graph` (dim 1),
/// fragment stage `fs_stroke`.
const SHADER: &str = include_str!("../../../shaders/render.wgsl");

/// Twin of the shader's `Frame`: a [`ViewStyle`] and the target's size.
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Frame {
    look: ViewStyle,
    size: [f32; 2],
    pad: [u32; 2],
}

const _: () = assert!(size_of::<Frame>() == 64);

/// Strokes as triangles (`shaders/render.wgsl`), reading the samples as vertex input: one
/// instance per polyline segment, three draw calls for a whole batch (its first segment,
/// the middle ones, its last, each instance reading samples i - 1 to i + 2).
#[derive(Debug)]
pub(super) struct Triangles {
    /// For dims 2, 3 and 4 (the positions' stride).
    xy: [wgpu::RenderPipeline; 3],
    graph: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
}

impl Triangles {
    pub(super) fn new(device: &wgpu::Device, format: wgpu::TextureFormat) -> Self {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("render.wgsl"),
            source: wgpu::ShaderSource::Wgsl(format!("{PALETTE}\n{SHADER}").into()),
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("render"),
            entries: &[layout_entry(
                0,
                wgpu::ShaderStages::VERTEX_FRAGMENT,
                wgpu::BufferBindingType::Uniform,
            )],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("render"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let make = |entry: &str, buffers: &[Option<wgpu::VertexBufferLayout<'_>>]| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(entry),
                layout: Some(&pipeline_layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some(entry),
                    compilation_options: Default::default(),
                    buffers,
                },
                primitive: wgpu::PrimitiveState {
                    topology: wgpu::PrimitiveTopology::TriangleStrip,
                    ..Default::default()
                },
                depth_stencil: None,
                multisample: wgpu::MultisampleState::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some("fs_stroke"),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format,
                        blend: Some(wgpu::BlendState::ALPHA_BLENDING),
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let attribute = |shader_location, format, offset| wgpu::VertexAttribute {
            format,
            offset,
            shader_location,
        };
        let buffer = |array_stride, attributes| wgpu::VertexBufferLayout {
            array_stride,
            step_mode: wgpu::VertexStepMode::Instance,
            attributes,
        };
        let (f2, f1, u1) = (
            wgpu::VertexFormat::Float32x2,
            wgpu::VertexFormat::Float32,
            wgpu::VertexFormat::Uint32,
        );
        // Samples i - 1, i, i + 1, i + 2, then the span words of i and i + 1.
        let points = [0, 1, 2, 3].map(|l| [attribute(l, f2, 0)]);
        let span = [4, 5].map(|l| [attribute(l, u1, 0)]);
        let xy = [2u64, 3, 4].map(|dim| {
            let mut buffers: Vec<_> = points.iter().map(|a| Some(buffer(4 * dim, a))).collect();
            buffers.extend(span.iter().map(|a| Some(buffer(4, a))));
            make("vs_xy", &buffers)
        });
        // The graph: t of samples i - 1 to i + 2 with the span words of i and i + 1 from
        // the (t, span) buffer, then x of the four samples.
        let ts = [
            vec![attribute(0, f1, 0)],
            vec![attribute(1, f1, 0), attribute(4, u1, 4)],
            vec![attribute(2, f1, 0), attribute(5, u1, 4)],
            vec![attribute(3, f1, 0)],
        ];
        let xs = [6, 7, 8, 9].map(|l| [attribute(l, f1, 0)]);
        let mut buffers: Vec<_> = ts.iter().map(|a| Some(buffer(8, a))).collect();
        buffers.extend(xs.iter().map(|a| Some(buffer(4, a))));
        let graph = make("vs_graph", &buffers);
        Triangles { xy, graph, layout }
    }

    /// Records the strokes into `encoder` (see [`super::Renderer::draw`]).
    pub(super) fn draw(&self, encoder: &mut wgpu::CommandEncoder, draw: &Draw<'_>) -> Result<()> {
        let &Draw {
            device,
            points,
            spans,
            view,
            style,
            ..
        } = draw;
        let frame = Frame {
            look: ViewStyle::of(view, style),
            size: view.size.map(|s| s as f32),
            pad: [0; 2],
        };
        let uniform = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("frame"),
            contents: bytemuck::bytes_of(&frame),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("frame"),
            layout: &self.layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: uniform.as_entire_binding(),
            }],
        });
        let stride = (spans.dim * 4) as u64;
        let n = spans.samples as u64;
        let mut pass = draw.pass(encoder, "strokes", draw.load());
        if n < 2 {
            return Ok(());
        }
        pass.set_bind_group(0, &group, &[]);
        pass.set_pipeline(match spans.dim {
            1 => &self.graph,
            d => &self.xy[d - 2],
        });
        // Segments `first..first + count`, instance j reading samples `at[0] + j` to
        // `at[3] + j`: where a neighbour would fall outside the buffer its slot repeats
        // a sample, which the span words say is not used (the batch's first sample starts
        // a spline, its last ends one).
        let mut segments = |first: u64, count: u64, at: [u64; 4]| {
            for (slot, &i) in at.iter().enumerate() {
                let slot = slot as u32;
                if spans.dim == 1 {
                    let t = spans.spans.slice(i * 8..(i + count) * 8);
                    pass.set_vertex_buffer(slot, t);
                    pass.set_vertex_buffer(4 + slot, points.slice(i * 4..(i + count) * 4));
                } else {
                    pass.set_vertex_buffer(slot, points.slice(i * stride..(i + count) * stride));
                }
            }
            if spans.dim != 1 {
                for (slot, i) in [(4, first), (5, first + 1)] {
                    pass.set_vertex_buffer(slot, spans.spans.slice(i * 4..(i + count) * 4));
                }
            }
            pass.draw(0..4, 0..count as u32);
        };
        let last = n - 1;
        segments(0, 1, [0, 0, 1, 2.min(last)]);
        if n >= 4 {
            segments(1, n - 3, [0, 1, 2, 3]);
        }
        if n >= 3 {
            segments(n - 2, 1, [n - 3, n - 2, n - 1, n - 1]);
        }
        Ok(())
    }
}
