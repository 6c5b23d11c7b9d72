//! Drawing samples as anti-aliased strokes (`shaders/render.wgsl`): a [`Renderer`] draws
//! the polylines of samples that are already on the device — a [`Resident`](super::Resident)'s, or any
//! vertex buffer laid out the same way — into a texture view the caller provides, one
//! instance per polyline segment, expanded on the device into a quad and shaded by its
//! distance to the segment. [`render`] does the whole picture (bounds, sampling within a
//! quarter pixel, evaluation on the device, drawing, one readback) for `hermite render`.

use wgpu::util::DeviceExt;

use super::Gpu;
use crate::curves::Curves;
use crate::error::{Error, Result};
use crate::sampling::{Derivatives, Layout, Sampling};

/// The shader: vertex stages `vs_xy` (dims 2 to 4) and `vs_graph` (dim 1), fragment
/// stage `fs_stroke`.
const SHADER: &str = include_str!("../../shaders/render.wgsl");

/// The top bits of a sample's span word: the last and the first sample of its spline (as
/// `LAST` and `FIRST` in the shader). The other bits are the spline's index.
const LAST: u32 = 1 << 31;
const FIRST: u32 = 1 << 30;

/// The texture format [`render`] draws into and [`Target`] makes.
pub const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

/// The margin [`render`] leaves around the batch's bounding box, on each side, as a
/// fraction of the picture's size.
pub const MARGIN: f64 = 0.05;

/// The polyline's largest distance from the curve, in pixels, when [`render`] chooses the
/// sampling.
pub const TOLERANCE_PX: f64 = 0.25;

/// The default stroke width, in pixels.
pub const LINE_WIDTH: f32 = 1.5;

/// Where the data goes on the target: data point `p` lands on pixel
/// `((p - centre) * scale) * (1, -1) + size / 2` (y up in the data, down in the picture;
/// pixel `(i, j)` covers `[i, i + 1] × [j, j + 1]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    /// The data point at the picture's centre.
    pub centre: [f64; 2],
    /// Pixels per data unit, the same along both axes.
    pub scale: f64,
    /// The target's size in pixels, width and height.
    pub size: [u32; 2],
}

impl View {
    /// The box `lo..hi` fitted into `size` with `margin` (a fraction of each side) left on
    /// every side, keeping the aspect ratio, centred.
    pub fn fit(lo: [f64; 2], hi: [f64; 2], size: [u32; 2], margin: f64) -> Self {
        let inner = |c: usize| f64::from(size[c]) * (1.0 - 2.0 * margin);
        let scale = (inner(0) / (hi[0] - lo[0])).min(inner(1) / (hi[1] - lo[1]));
        View {
            centre: [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])],
            scale,
            size,
        }
    }

    /// The pixel position of data point `p` (x right, y down).
    pub fn to_pixel(&self, p: [f64; 2]) -> [f64; 2] {
        [
            (p[0] - self.centre[0]) * self.scale + 0.5 * f64::from(self.size[0]),
            (self.centre[1] - p[1]) * self.scale + 0.5 * f64::from(self.size[1]),
        ]
    }
}

/// The strokes' colours.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Palette {
    /// A colour per spline, hues a golden angle apart, `hsl(h, 70 %, 40 %)` (the SVG
    /// output's colours).
    Hues,
    /// One colour, straight RGBA in 0..1, for every spline.
    Solid([f32; 4]),
}

impl Palette {
    /// Spline `s`'s colour, straight RGBA in 0..1: what the shader computes, here on the
    /// CPU (for a reference picture, or a legend).
    pub fn colour(&self, s: usize) -> [f32; 4] {
        match *self {
            Palette::Solid(c) => c,
            Palette::Hues => {
                let h = ((s % 65536) as f64 * 0.381_966_011).fract();
                let (l, sat) = (0.4, 0.7);
                let q = l * (1.0 + sat);
                let p = 2.0 * l - q;
                let channel = |t: f64| {
                    let t = t.rem_euclid(1.0);
                    (if t < 1.0 / 6.0 {
                        p + (q - p) * 6.0 * t
                    } else if t < 0.5 {
                        q
                    } else if t < 2.0 / 3.0 {
                        p + (q - p) * (2.0 / 3.0 - t) * 6.0
                    } else {
                        p
                    }) as f32
                };
                [
                    channel(h + 1.0 / 3.0),
                    channel(h),
                    channel(h - 1.0 / 3.0),
                    1.0,
                ]
            }
        }
    }
}

/// How strokes look.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Style {
    /// The stroke width in pixels (positive and finite).
    pub line_width: f32,
    /// The colours.
    pub palette: Palette,
}

impl Default for Style {
    fn default() -> Self {
        Style {
            line_width: LINE_WIDTH,
            palette: Palette::Hues,
        }
    }
}

impl Style {
    /// Refuses a width that is not positive and finite.
    pub fn validate(&self) -> Result<()> {
        if self.line_width > 0.0 && self.line_width.is_finite() {
            Ok(())
        } else {
            Err(Error::Invalid(format!(
                "line width {}: expected a positive, finite number of pixels",
                self.line_width
            )))
        }
    }
}

/// What a [`Renderer`] needs besides the positions, made once per [`Layout`]: per sample
/// a span word, its spline's index with a bit on each spline's first sample and one on its
/// last (so that no segment joins two splines, and each spline gets its colour, in one
/// draw); for 1-D splines each word goes beside the sample's knot parameter, the graph's
/// abscissa.
#[derive(Debug)]
pub struct Spans {
    /// `u32` per sample; for dim 1, `(f32 t, u32 span)` per sample.
    spans: wgpu::Buffer,
    samples: usize,
    dim: usize,
}

impl Spans {
    /// The spans of `layout` (the layout of `curves`' samples), uploaded to `device`.
    pub fn new(device: &wgpu::Device, curves: &Curves, layout: &Layout) -> Result<Self> {
        layout.check_matches(curves)?;
        if layout.splines() >= FIRST as usize {
            return Err(Error::Invalid(format!(
                "{} splines: the renderer draws at most 2^30 - 1 in one batch",
                layout.splines()
            )));
        }
        let mut spans = vec![0u32; layout.len().max(1)];
        for s in 0..layout.splines() {
            let r = layout.spline(s);
            if !r.is_empty() {
                spans[r.clone()].fill(s as u32);
                spans[r.start] |= FIRST;
                spans[r.end - 1] |= LAST;
            }
        }
        let words: Vec<u32> = if layout.dim == 1 {
            let mut words = Vec::with_capacity(2 * spans.len());
            for s in 0..layout.splines() {
                let r = layout.spline(s);
                for ((_, t), span) in layout.parameters(curves, s).zip(&spans[r]) {
                    words.extend([(t as f32).to_bits(), *span]);
                }
            }
            words.resize(words.len().max(2), 0);
            words
        } else {
            spans
        };
        Ok(Spans {
            spans: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("spans"),
                contents: bytemuck::cast_slice(&words),
                usage: wgpu::BufferUsages::VERTEX,
            }),
            samples: layout.len(),
            dim: layout.dim,
        })
    }

    /// The polyline segments drawn (instances), those across two splines included.
    pub fn instances(&self) -> usize {
        self.samples.saturating_sub(1)
    }
}

/// The shader's `Frame`.
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Uniforms {
    centre: [f32; 2],
    scale: [f32; 2],
    half: [f32; 2],
    size: [f32; 2],
    radius: f32,
    palette: u32,
    pad: [u32; 2],
    solid: [f32; 4],
}

/// Draws polylines of samples as anti-aliased strokes into a texture view of the format it
/// was made for, reading the samples as vertex input: three draw calls for a whole batch
/// (its first segment, the middle ones, its last, each instance reading samples i - 1 to
/// i + 2).
#[derive(Debug)]
pub struct Renderer {
    /// For dims 2, 3 and 4 (the positions' stride).
    xy: [wgpu::RenderPipeline; 3],
    graph: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
}

impl Renderer {
    /// The pipelines for targets of `format` on `device` (a `Gpu`'s, or the caller's own).
    pub fn new(device: &wgpu::Device, format: wgpu::TextureFormat) -> Result<Self> {
        let validation = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let renderer = Renderer::build(device, format);
        match pollster::block_on(validation.pop()) {
            Some(e) => Err(Error::gpu_from("creating the render pipelines", e)),
            None => Ok(renderer),
        }
    }

    fn build(device: &wgpu::Device, format: wgpu::TextureFormat) -> Self {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("render.wgsl"),
            source: wgpu::ShaderSource::Wgsl(SHADER.into()),
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("render"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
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
        Renderer { xy, graph, layout }
    }

    /// Records a render pass into `encoder` that draws, into `target`, the polylines of
    /// `points` (positions laid out as `spans`' layout says: `dim` f32 per sample, as a
    /// [`Resident`](super::Resident)'s) mapped by `view`, with `style`. `clear` fills the
    /// target first (e.g. white); `None` draws over what is there.
    #[expect(
        clippy::too_many_arguments,
        reason = "a draw's whole context, as wgpu's own draw calls take it"
    )]
    pub fn draw(
        &self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::TextureView,
        clear: Option<wgpu::Color>,
        points: &wgpu::Buffer,
        spans: &Spans,
        view: &View,
        style: &Style,
    ) -> Result<()> {
        style.validate()?;
        let solid = match style.palette {
            Palette::Hues => [0.0; 4],
            Palette::Solid(c) => c,
        };
        let frame = Uniforms {
            centre: view.centre.map(|c| c as f32),
            scale: [view.scale as f32, -view.scale as f32],
            half: view.size.map(|s| 0.5 * s as f32),
            size: view.size.map(|s| s as f32),
            radius: 0.5 * style.line_width,
            palette: u32::from(matches!(style.palette, Palette::Solid(_))),
            pad: [0; 2],
            solid,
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
        if n > 0 && points.size() < n * stride {
            return Err(Error::Invalid(format!(
                "the points buffer holds {} bytes, {} samples of dim {} need {}",
                points.size(),
                n,
                spans.dim,
                n * stride
            )));
        }
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("strokes"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: target,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: clear.map_or(wgpu::LoadOp::Load, wgpu::LoadOp::Clear),
                    store: wgpu::StoreOp::Store,
                },
            })],
            ..Default::default()
        });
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

/// A texture to draw into and read back: [`FORMAT`], `RENDER_ATTACHMENT | COPY_SRC`.
#[derive(Debug)]
pub struct Target {
    /// The texture.
    pub texture: wgpu::Texture,
    /// Its view, for [`Renderer::draw`].
    pub view: wgpu::TextureView,
    /// Width and height in pixels.
    pub size: [u32; 2],
}

impl Target {
    /// A `size` target on `gpu`'s device; a side of 0 or past the device's
    /// `max_texture_dimension_2d` is refused.
    pub fn new(gpu: &Gpu, size: [u32; 2]) -> Result<Self> {
        check_size(size, gpu.limits())?;
        let texture = gpu.device().create_texture(&wgpu::TextureDescriptor {
            label: Some("picture"),
            size: wgpu::Extent3d {
                width: size[0],
                height: size[1],
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let view = texture.create_view(&Default::default());
        Ok(Target {
            texture,
            view,
            size,
        })
    }

    /// Records the copy of the texture into a buffer (rows padded to 256 bytes), for
    /// [`Target::read`]: separate, so that the copy can go in the drawing's submission.
    pub fn copy(&self, gpu: &Gpu, encoder: &mut wgpu::CommandEncoder) -> wgpu::Buffer {
        let row = self.padded_row();
        let buffer = gpu.device().create_buffer(&wgpu::BufferDescriptor {
            label: Some("picture readback"),
            size: u64::from(row) * u64::from(self.size[1]),
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        encoder.copy_texture_to_buffer(
            self.texture.as_image_copy(),
            wgpu::TexelCopyBufferInfo {
                buffer: &buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(row),
                    rows_per_image: None,
                },
            },
            self.texture.size(),
        );
        buffer
    }

    /// Waits for `buffer` (from [`Target::copy`], submitted) and returns the picture,
    /// RGBA8 rows top to bottom, without the padding.
    pub fn read(&self, gpu: &Gpu, buffer: &wgpu::Buffer) -> Result<Image> {
        let (row, width) = (self.padded_row() as usize, self.size[0] as usize * 4);
        let rgba = gpu
            .device
            .read(buffer, buffer.size(), "the picture", |view| {
                let mut rgba = Vec::with_capacity(width * self.size[1] as usize);
                for r in view.chunks_exact(row) {
                    rgba.extend_from_slice(&r[..width]);
                }
                rgba
            })?;
        Ok(Image {
            width: self.size[0],
            height: self.size[1],
            rgba,
        })
    }

    fn padded_row(&self) -> u32 {
        (self.size[0] * 4).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT)
    }
}

/// Refuses a picture side of 0 or past the device's `max_texture_dimension_2d`.
pub fn check_size(size: [u32; 2], limits: &wgpu::Limits) -> Result<()> {
    let most = limits.max_texture_dimension_2d;
    if size.iter().any(|&s| s == 0 || s > most) {
        return Err(Error::Invalid(format!(
            "picture size {}x{}: each side must be 1 to {most} pixels on this device",
            size[0], size[1]
        )));
    }
    Ok(())
}

/// A picture read back: RGBA8, straight alpha, rows top to bottom.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Image {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height * 4` bytes.
    pub rgba: Vec<u8>,
}

/// What [`render`] draws.
#[derive(Debug, Clone, PartialEq)]
pub struct Picture {
    /// Width and height in pixels.
    pub size: [u32; 2],
    /// The strokes.
    pub style: Style,
    /// The sampling; `None` samples within [`TOLERANCE_PX`] of the curve, in pixels.
    pub sampling: Option<Sampling>,
}

impl Default for Picture {
    fn default() -> Self {
        Picture {
            size: [1024, 1024],
            style: Style::default(),
            sampling: None,
        }
    }
}

/// The view [`render`] uses for `curves` at `size`: their exact bounding box
/// ([`Curves::bounds_xy`]) fitted with [`MARGIN`] on each side.
pub fn view_of(curves: &Curves, size: [u32; 2]) -> View {
    let (lo, hi) = curves.bounds_xy();
    View::fit(lo, hi, size, MARGIN)
}

/// The sampling [`render`] uses by default: within [`TOLERANCE_PX`] of the curve at
/// `view`'s scale.
pub fn sampling_for(view: &View) -> Sampling {
    Sampling::Tolerance(TOLERANCE_PX / view.scale)
}

/// Draws `curves` as [`Picture`] says, on a white background: evaluated on the device
/// into a [`Resident`](super::Resident), drawn from there in one draw call, read back once.
pub fn render(gpu: &Gpu, curves: &Curves, picture: &Picture) -> Result<Image> {
    picture.style.validate()?;
    check_size(picture.size, gpu.limits())?;
    let view = view_of(curves, picture.size);
    let sampling = picture
        .sampling
        .clone()
        .unwrap_or_else(|| sampling_for(&view));
    sampling.validate()?;
    let resident = gpu.evaluate_resident(curves, &sampling, Derivatives::None)?;
    let renderer = Renderer::new(gpu.device(), FORMAT)?;
    let canvas = Canvas::new(gpu, curves, &resident.layout, picture.size)?;
    canvas.draw(gpu, &renderer, &resident.points, &view, &picture.style)
}

/// A [`Target`] and the [`Spans`] of one layout: what drawing the same batch frame after
/// frame reuses.
#[derive(Debug)]
pub struct Canvas {
    /// The texture drawn into.
    pub target: Target,
    /// The layout's spans.
    pub spans: Spans,
}

impl Canvas {
    /// A target of `size` and the spans of `layout` (of `curves`).
    pub fn new(gpu: &Gpu, curves: &Curves, layout: &Layout, size: [u32; 2]) -> Result<Self> {
        gpu.device.scoped("preparing the picture", || {
            Ok(Canvas {
                target: Target::new(gpu, size)?,
                spans: Spans::new(gpu.device(), curves, layout)?,
            })
        })
    }

    /// Draws `points` (laid out as the spans' layout) on white and reads the picture back.
    pub fn draw(
        &self,
        gpu: &Gpu,
        renderer: &Renderer,
        points: &wgpu::Buffer,
        view: &View,
        style: &Style,
    ) -> Result<Image> {
        let buffer = gpu.device.scoped("drawing", || {
            let mut encoder =
                gpu.device()
                    .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                        label: Some("strokes"),
                    });
            renderer.draw(
                gpu.device(),
                &mut encoder,
                &self.target.view,
                Some(wgpu::Color::WHITE),
                points,
                &self.spans,
                view,
                style,
            )?;
            let buffer = self.target.copy(gpu, &mut encoder);
            gpu.queue().submit([encoder.finish()]);
            Ok(buffer)
        })?;
        self.target.read(gpu, &buffer)
    }
}
