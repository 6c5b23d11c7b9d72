//! Drawing samples as anti-aliased strokes: a [`Renderer`] draws the polylines of samples
//! that are already on the device — a [`Resident`](super::Resident)'s, or any buffer laid
//! out the same way — into a texture view the caller provides, by one of two rasterisers
//! ([`Method`]): triangles (`shaders/render.wgsl`: one instance per polyline segment,
//! expanded on the device into a quad and shaded by its distance to the segment), or tiles
//! (`shaders/raster.wgsl`: a compute rasteriser binning the segments into tiles in order and
//! compositing each pixel front to back until it is opaque), which is faster where strokes
//! cover the picture many times over. [`render`] does the whole picture (bounds, sampling
//! within a quarter pixel, evaluation on the device, drawing, one readback) for
//! `hermite render`.

use wgpu::util::DeviceExt;

use super::Gpu;
use super::buffers::buffer;
use super::place::{SCAN_BLOCK, scan_levels};
use crate::curves::Curves;
use crate::error::{Error, Result};
use crate::sampling::{Derivatives, Layout, Sampling};

/// The triangles' shader: vertex stages `vs_xy` (dims 2 to 4) and `vs_graph` (dim 1),
/// fragment stage `fs_stroke`.
const SHADER: &str = include_str!("../../shaders/render.wgsl");

/// The tile rasteriser's passes: `bin_count`, `tile_starts`, `bin_scatter`, `raster`.
const RASTER: &str = include_str!("../../shaders/raster.wgsl");

/// The strokes' colours, put before each of the two.
const PALETTE: &str = include_str!("../../shaders/palette.wgsl");

/// The prefix sum between `bin_count` and `tile_starts`.
const SCAN: &str = include_str!("../../shaders/scan.wgsl");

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
    /// The control polygons' length, in data units of the drawn plane.
    length: f64,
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
        // The drawn plane's points of each node: (x, y), or (t, x) for dim 1.
        let dim = curves.dim();
        let length: f64 = (0..curves.len())
            .map(|s| {
                let (x, p) = (curves.knots(s), curves.points(s));
                let node = |k: usize| match dim {
                    1 => (x[k], p[k]),
                    _ => (p[k * dim], p[k * dim + 1]),
                };
                (1..x.len())
                    .map(|k| {
                        let ((a0, a1), (b0, b1)) = (node(k - 1), node(k));
                        (b0 - a0).hypot(b1 - a1)
                    })
                    .sum::<f64>()
            })
            .sum();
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
                usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::STORAGE,
            }),
            length,
            samples: layout.len(),
            dim: layout.dim,
        })
    }

    /// The polyline segments drawn (instances), those across two splines included.
    pub fn instances(&self) -> usize {
        self.samples.saturating_sub(1)
    }

    /// About how many times over the strokes cover `view`'s picture: the control
    /// polygons' length in pixels times the stroke's width with the filter's pixel, over
    /// the picture's area.
    pub fn cover(&self, view: &View, style: &Style) -> f64 {
        let area = f64::from(view.size[0]) * f64::from(view.size[1]);
        self.length * view.scale * (f64::from(style.line_width) + 1.0) / area
    }
}

/// How [`Renderer::draw`] rasterises.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// [`Method::Tiles`] where the strokes cover the picture [`DENSE`] times over or more
    /// ([`Spans::cover`]), else [`Method::Triangles`].
    #[default]
    Auto,
    /// Two triangles per polyline segment, blended back to front by the GPU's rasteriser:
    /// the cost grows with the pixels the strokes cover, each time they cover them.
    Triangles,
    /// A compute rasteriser: the segments binned into tiles in order, each pixel
    /// composited front to back until it is opaque, so that strokes hidden behind others
    /// cost (almost) nothing.
    Tiles,
}

/// How many times over the strokes must cover the picture for [`Method::Auto`] to draw
/// with tiles (measured on lavapipe; see the README's rendering section).
pub const DENSE: f64 = 40.0;

/// Draws polylines of samples that are on the device as anti-aliased strokes into a
/// texture view of the format it was made for, by triangles or by tiles ([`Method`]).
#[derive(Debug)]
pub struct Renderer {
    triangles: Triangles,
    tiles: Tiles,
    method: Method,
    max_binding: Option<u64>,
}

impl Renderer {
    /// The pipelines for targets of `format` on `device` (a `Gpu`'s, or the caller's own).
    pub fn new(device: &wgpu::Device, format: wgpu::TextureFormat) -> Result<Self> {
        let validation = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let renderer = Renderer {
            triangles: Triangles::new(device, format),
            tiles: Tiles::new(device, format),
            method: Method::Auto,
            max_binding: None,
        };
        match pollster::block_on(validation.pop()) {
            Some(e) => Err(Error::gpu_from("creating the render pipelines", e)),
            None => Ok(renderer),
        }
    }

    /// Chooses the rasteriser ([`Method::Auto`] unless set).
    pub fn set_method(&mut self, method: Method) {
        self.method = method;
    }

    /// Caps every storage binding the tile rasteriser makes at `bytes` (below the device's
    /// own limit), so that small batches take several chunks, bands and slices: for tests.
    pub fn set_max_binding(&mut self, bytes: Option<u64>) {
        self.max_binding = bytes;
    }

    /// Draws, into `target`, the polylines of `points` (positions laid out as `spans`'
    /// layout says: `dim` f32 per sample, as a [`Resident`](super::Resident)'s; the buffer
    /// needs `VERTEX` usage for triangles, `STORAGE` for tiles, as a `Resident`'s has) mapped
    /// by `view` (whose size is the target's), with `style`. `clear` fills the target
    /// first (e.g. white); `None` draws over what is there. The pass that puts the strokes
    /// on `target` is recorded into `encoder`, for the caller to submit; tiles also submit
    /// their binning and compositing on `queue` during the call, with a small readback
    /// per chunk of the batch to size its lists.
    #[expect(
        clippy::too_many_arguments,
        reason = "a draw's whole context, as wgpu's own draw calls take it"
    )]
    pub fn draw(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::TextureView,
        clear: Option<wgpu::Color>,
        points: &wgpu::Buffer,
        spans: &Spans,
        view: &View,
        style: &Style,
    ) -> Result<()> {
        style.validate()?;
        let (n, bytes) = (spans.samples as u64, (spans.samples * spans.dim * 4) as u64);
        if n > 0 && points.size() < bytes {
            return Err(Error::Invalid(format!(
                "the points buffer holds {} bytes, {n} samples of dim {} need {bytes}",
                points.size(),
                spans.dim,
            )));
        }
        let tiles = match self.method {
            Method::Auto => spans.cover(view, style) >= DENSE,
            Method::Triangles => false,
            Method::Tiles => true,
        };
        if tiles {
            let max = self.max_binding;
            self.tiles.draw(
                device, queue, encoder, target, clear, points, spans, view, style, max,
            )
        } else {
            self.triangles
                .draw(device, encoder, target, clear, points, spans, view, style)
        }
    }
}

/// What both rasterisers' shaders take from a view and a style: data to pixels
/// (`(p - centre) * scale + half`, y down), half the line width, and the palette (1 and
/// `solid` for one colour, 0 for the hues).
struct Look {
    centre: [f32; 2],
    scale: [f32; 2],
    half: [f32; 2],
    radius: f32,
    palette: u32,
    solid: [f32; 4],
}

impl Look {
    fn of(view: &View, style: &Style) -> Self {
        let (palette, solid) = match style.palette {
            Palette::Hues => (0, [0.0; 4]),
            Palette::Solid(c) => (1, c),
        };
        Look {
            centre: view.centre.map(|c| c as f32),
            scale: [view.scale as f32, -view.scale as f32],
            half: view.size.map(|s| 0.5 * s as f32),
            radius: 0.5 * style.line_width,
            palette,
            solid,
        }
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

/// Strokes as triangles (`shaders/render.wgsl`), reading the samples as vertex input: one
/// instance per polyline segment, three draw calls for a whole batch (its first segment,
/// the middle ones, its last, each instance reading samples i - 1 to i + 2).
#[derive(Debug)]
struct Triangles {
    /// For dims 2, 3 and 4 (the positions' stride).
    xy: [wgpu::RenderPipeline; 3],
    graph: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
}

impl Triangles {
    fn new(device: &wgpu::Device, format: wgpu::TextureFormat) -> Self {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("render.wgsl"),
            source: wgpu::ShaderSource::Wgsl(format!("{PALETTE}\n{SHADER}").into()),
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
        Triangles { xy, graph, layout }
    }

    /// Records the strokes into `encoder` (see [`Renderer::draw`]).
    #[expect(
        clippy::too_many_arguments,
        reason = "a draw's whole context, as wgpu's own draw calls take it"
    )]
    fn draw(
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
        let look = Look::of(view, style);
        let frame = Uniforms {
            centre: look.centre,
            scale: look.scale,
            half: look.half,
            size: view.size.map(|s| s as f32),
            radius: look.radius,
            palette: look.palette,
            pad: [0; 2],
            solid: look.solid,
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

/// The side of a bin tile, in pixels (`TILE` in the shader).
const TILE_PX: u32 = 64;

/// The most pieces one chunk holds: a list entry keeps a piece's index in 23 bits, and
/// the blocks of its tile it meets above them (`INDEX_BITS` in shaders/raster.wgsl).
const MOST_PIECES: u64 = 1 << 23;

/// Most list entries one `raster` dispatch walks per pixel: 224 batches of 256, about
/// 62 500 loop iterations, within llvmpipe's 65 535.
const SLICE: u32 = 57_344;

/// Loop iterations one invocation of the bin passes may take: llvmpipe ends an
/// invocation's loops after 65 535, and real GPUs have watchdogs.
const BIN_WORK: u32 = 60_000;

/// Pieces per invocation of the bin passes unless a block runs past its budget: about
/// 4 iterations a piece on the pictures measured, a sixth of `BIN_WORK`.
const BLOCK: u64 = 4096;

/// The render pass that puts the composited strokes on the caller's target: a triangle
/// over the whole target, each fragment its pixel's premultiplied colour, blended over
/// what is there (rows outside the band give nothing).
const RESOLVE: &str = r"
struct Band { width: u32, first: u32, rows: u32, pad: u32 }
@group(0) @binding(0) var<uniform> band: Band;
@group(0) @binding(1) var<storage, read> accum: array<vec4<f32>>;

@vertex
fn vs_cover(@builtin(vertex_index) v: u32) -> @builtin(position) vec4<f32> {
    let corner = vec2<f32>(f32((v << 1u) & 2u), f32(v & 2u));
    return vec4<f32>(corner.x * 2.0 - 1.0, 1.0 - corner.y * 2.0, 0.0, 1.0);
}

@fragment
fn fs_resolve(@builtin(position) at: vec4<f32>) -> @location(0) vec4<f32> {
    let x = u32(at.x);
    let y = u32(at.y);
    if x >= band.width || y < band.first || y - band.first >= band.rows {
        return vec4<f32>(0.0);
    }
    return accum[(y - band.first) * band.width + x];
}
";

/// The shader's `Params`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, bytemuck::Pod, bytemuck::Zeroable)]
struct Params {
    solid: [f32; 4],
    centre: [f32; 2],
    scale: [f32; 2],
    half: [f32; 2],
    radius: f32,
    palette: u32,
    dim: u32,
    points_base: u32,
    spans_base: u32,
    first: u32,
    pieces: u32,
    block: u32,
    blocks: u32,
    tiles_x: u32,
    tiles_y: u32,
    band: u32,
    width: u32,
    rows: u32,
    slice: u32,
    slice_len: u32,
    budget: u32,
    pad: u32,
}

/// What every band and chunk of one [`Tiles::draw`] shares.
struct Frame<'a> {
    device: &'a wgpu::Device,
    queue: &'a wgpu::Queue,
    points: &'a wgpu::Buffer,
    spans: &'a Spans,
    /// The largest storage binding, and the alignment of a binding's offset.
    binding: u64,
    align: u64,
    /// f32 per sample in `points`, u32 per sample in the spans.
    floats: u64,
    words: u64,
    /// The parameters common to every pass.
    base: Params,
}

/// Strokes by a compute rasteriser (`shaders/raster.wgsl`), reading the samples from
/// storage: the pieces binned into 64-pixel tiles in order (a count, a prefix sum, a
/// scatter), each pixel composited front to back from its tile's list until it is opaque,
/// then one render pass blending the result onto the target. Large batches go in chunks of
/// pieces, the last first; tall pictures in bands of rows.
#[derive(Debug)]
struct Tiles {
    bin_count: wgpu::ComputePipeline,
    bin_scatter: wgpu::ComputePipeline,
    tile_starts: wgpu::ComputePipeline,
    raster: wgpu::ComputePipeline,
    tile_flags: wgpu::ComputePipeline,
    scan_blocks: wgpu::ComputePipeline,
    add_blocks: wgpu::ComputePipeline,
    resolve: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    resolve_layout: wgpu::BindGroupLayout,
}

/// A storage or uniform binding entry of a layout.
fn entry(
    binding: u32,
    visibility: wgpu::ShaderStages,
    ty: wgpu::BufferBindingType,
) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Buffer {
            ty,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

/// One compute pass of `workgroups` (x, y) workgroups.
fn dispatch(
    encoder: &mut wgpu::CommandEncoder,
    pipeline: &wgpu::ComputePipeline,
    group: &wgpu::BindGroup,
    workgroups: (u32, u32),
) {
    let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
        label: Some("strokes"),
        timestamp_writes: None,
    });
    pass.set_pipeline(pipeline);
    pass.set_bind_group(0, group, &[]);
    pass.dispatch_workgroups(workgroups.0, workgroups.1, 1);
}

impl Tiles {
    fn new(device: &wgpu::Device, format: wgpu::TextureFormat) -> Self {
        use wgpu::BufferBindingType as B;
        use wgpu::ShaderStages as S;
        let module = |label, source: &str| {
            device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(label),
                source: wgpu::ShaderSource::Wgsl(source.into()),
            })
        };
        let (strokes, scan, resolve) = (
            module("raster.wgsl", &format!("{PALETTE}\n{RASTER}")),
            module("scan.wgsl", SCAN),
            module("resolve", RESOLVE),
        );
        let storage = |read_only| B::Storage { read_only };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("strokes"),
            entries: &[
                entry(0, S::COMPUTE, B::Uniform),
                entry(1, S::COMPUTE, storage(true)),
                entry(2, S::COMPUTE, storage(true)),
                entry(3, S::COMPUTE, storage(false)),
                entry(4, S::COMPUTE, storage(false)),
                entry(5, S::COMPUTE, storage(false)),
                entry(6, S::COMPUTE, storage(false)),
                entry(7, S::COMPUTE, storage(false)),
                entry(8, S::COMPUTE, storage(false)),
            ],
        });
        let resolve_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("resolve"),
            entries: &[
                entry(0, S::FRAGMENT, B::Uniform),
                entry(1, S::FRAGMENT, storage(true)),
            ],
        });
        let pipeline_layout = |layout: &wgpu::BindGroupLayout| {
            device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: None,
                bind_group_layouts: &[Some(layout)],
                immediate_size: 0,
            })
        };
        let compute = pipeline_layout(&layout);
        let make =
            |module: &wgpu::ShaderModule, layout: Option<&wgpu::PipelineLayout>, entry: &str| {
                device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some(entry),
                    layout,
                    module,
                    entry_point: Some(entry),
                    // Every workgroup variable is written before it is read.
                    compilation_options: wgpu::PipelineCompilationOptions {
                        zero_initialize_workgroup_memory: false,
                        ..Default::default()
                    },
                    cache: None,
                })
            };
        let resolve = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("resolve"),
            layout: Some(&pipeline_layout(&resolve_layout)),
            vertex: wgpu::VertexState {
                module: &resolve,
                entry_point: Some("vs_cover"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: None,
            multisample: wgpu::MultisampleState::default(),
            fragment: Some(wgpu::FragmentState {
                module: &resolve,
                entry_point: Some("fs_resolve"),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format,
                    blend: Some(wgpu::BlendState::PREMULTIPLIED_ALPHA_BLENDING),
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        });
        Tiles {
            bin_count: make(&strokes, Some(&compute), "bin_count"),
            bin_scatter: make(&strokes, Some(&compute), "bin_scatter"),
            tile_starts: make(&strokes, Some(&compute), "tile_starts"),
            raster: make(&strokes, Some(&compute), "raster"),
            tile_flags: make(&strokes, Some(&compute), "tile_flags"),
            scan_blocks: make(&scan, None, "scan_blocks"),
            add_blocks: make(&scan, None, "add_blocks"),
            resolve,
            layout,
            resolve_layout,
        }
    }

    /// Submits the binning and compositing on `queue` and records the pass that puts the
    /// strokes on `target` into `encoder` (see [`Renderer::draw`]), every binding capped at
    /// `max_binding` bytes where given.
    #[expect(
        clippy::too_many_arguments,
        reason = "a draw's whole context, as wgpu's own draw calls take it"
    )]
    fn draw(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        target: &wgpu::TextureView,
        clear: Option<wgpu::Color>,
        points: &wgpu::Buffer,
        spans: &Spans,
        view: &View,
        style: &Style,
        max_binding: Option<u64>,
    ) -> Result<()> {
        use wgpu::BufferUsages as U;
        let n = spans.samples as u64;
        let floats = spans.dim as u64;
        let words = if spans.dim == 1 { 2 } else { 1 };
        if n > 1 && !points.usage().contains(U::STORAGE) {
            return Err(Error::Invalid(
                "the points buffer needs STORAGE usage: the renderer reads it in compute passes"
                    .into(),
            ));
        }
        let limits = device.limits();
        let binding = limits
            .max_storage_buffer_binding_size
            .min(limits.max_buffer_size)
            .min(u64::from(u32::MAX))
            .min(max_binding.unwrap_or(u64::MAX))
            / 16
            * 16;
        let align = u64::from(limits.min_storage_buffer_offset_alignment);
        let [width, height] = view.size;
        // Bands of rows whose composited pixels (16 bytes each) fit one binding.
        let mut band_rows = (binding / (16 * u64::from(width))).min(u64::from(height)) as u32;
        if band_rows > TILE_PX {
            band_rows -= band_rows % TILE_PX;
        }
        if band_rows == 0 || binding < align + 64 * 16 {
            return Err(Error::Invalid(format!(
                "a picture {width} pixels wide does not fit this device's {binding}-byte bindings"
            )));
        }
        let look = Look::of(view, style);
        let frame = Frame {
            device,
            queue,
            points,
            spans,
            binding,
            align,
            floats,
            words,
            base: Params {
                solid: look.solid,
                centre: look.centre,
                scale: look.scale,
                half: look.half,
                radius: look.radius,
                palette: look.palette,
                dim: spans.dim as u32,
                width,
                ..Params::default()
            },
        };
        let mut load = clear.map_or(wgpu::LoadOp::Load, wgpu::LoadOp::Clear);
        for band in (0..height).step_by(band_rows as usize) {
            let rows = band_rows.min(height - band);
            let accum = self.band(&frame, band, rows)?;
            // Put the band on the target.
            let uniform = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("band"),
                contents: bytemuck::cast_slice(&[width, band, rows, 0]),
                usage: U::UNIFORM,
            });
            let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("resolve"),
                layout: &self.resolve_layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: uniform.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: accum.as_entire_binding(),
                    },
                ],
            });
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("strokes onto the target"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: target,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load,
                        store: wgpu::StoreOp::Store,
                    },
                })],
                ..Default::default()
            });
            pass.set_pipeline(&self.resolve);
            pass.set_bind_group(0, &group, &[]);
            pass.draw(0..3, 0..1);
            load = wgpu::LoadOp::Load;
        }
        Ok(())
    }

    /// Composites the band of `rows` rows from `band` down: chunk by chunk from the
    /// batch's last piece, each counted, scanned, read back (the tiles' starts, to size
    /// the lists), scattered and composited. Returns the band's composited pixels.
    fn band(&self, f: &Frame<'_>, band: u32, rows: u32) -> Result<wgpu::Buffer> {
        use wgpu::BufferUsages as U;
        let device = f.device;
        let width = f.base.width;
        let tiles_x = width.div_ceil(TILE_PX);
        let tiles_y = rows.div_ceil(TILE_PX);
        let tiles = u64::from(tiles_x * tiles_y);
        let entries = f.binding / 4;
        // A piece's iterations in `walk` at most: itself, its rows of tiles, and the tiles,
        // at most a band of the stroke's width along the rows and columns it crosses.
        let wide = (2.0 * (f.base.radius + 0.515) / TILE_PX as f32).ceil() as u64 + 3;
        let worst = (1 + u64::from(tiles_y) + u64::from(tiles_x + tiles_y) * wide)
            .min(1 + u64::from(tiles_y) + tiles);
        let budget = u64::from(BIN_WORK).saturating_sub(worst);
        let safe = (budget / worst).max(1);
        let mut block = BLOCK.max(safe);
        // Blocks a chunk may hold: their counts within a binding and a scan's 65 535
        // workgroups, their entries within u32 (a block's walk bins at most 4 a step).
        let most_blocks = ((entries - 1) / tiles)
            .min((65_535 * SCAN_BLOCK as u64 - 1) / tiles)
            .min(u64::from(u32::MAX) / (4 * u64::from(BIN_WORK)));
        if most_blocks == 0 || budget == 0 {
            return Err(Error::Invalid(format!(
                "a picture of {tiles} tiles does not fit this device's {}-byte bindings",
                f.binding
            )));
        }
        // Pieces a chunk may hold: its blocks' counts, its samples and its pieces must
        // each fit one binding.
        let by_samples = |per: u64| (f.binding - f.align) / (4 * per) - 1;
        let most = by_samples(f.floats)
            .min(by_samples(f.words))
            .min(f.binding / 16)
            .min(MOST_PIECES)
            .min(f.spans.samples.saturating_sub(1) as u64);
        let mut take = most.min(most_blocks * block);
        let accum = buffer(
            device,
            "composited pixels",
            u64::from(width) * u64::from(rows) * 16,
            U::STORAGE | U::COPY_DST,
        );
        let pieces = buffer(device, "pieces", take * 16, U::STORAGE);
        let owners = buffer(device, "owners", take * 4, U::STORAGE);
        // The tiles' starts, the total and the flag; the tiles' and blocks' opacity.
        let blocks = u64::from(width.div_ceil(16) * rows.div_ceil(16));
        let state = buffer(
            device,
            "tile state",
            (2 * tiles + 2 + blocks) * 4,
            U::STORAGE | U::COPY_SRC | U::COPY_DST,
        );
        let readback = buffer(
            device,
            "tile starts readback",
            (tiles + 2) * 4,
            U::MAP_READ | U::COPY_DST,
        );
        let mut counts = buffer(device, "tile counts", 16, U::STORAGE | U::COPY_DST);
        let mut lists = buffer(device, "tile lists", 16, U::STORAGE);
        let mut encoder = device.create_command_encoder(&Default::default());
        encoder.clear_buffer(&accum, 0, None);
        encoder.clear_buffer(&state, 0, None);
        f.queue.submit([encoder.finish()]);
        let mut end = f.spans.samples.saturating_sub(1) as u64;
        // The front chunk (the batch's last pieces) a quarter of the others: it makes most
        // tiles opaque, and a short list walks in one slice; the chunks behind it are then
        // mostly passed over.
        let mut front = true;
        let mut front_take = (take / 4).max(1);
        while end > 0 {
            let p = if front {
                front_take.min(take).min(end)
            } else {
                take.min(end)
            };
            let first = end - p;
            let blocks = p.div_ceil(block);
            let cells = blocks * tiles + 1;
            if counts.size() < cells * 4 {
                counts = buffer(device, "tile counts", cells * 4, U::STORAGE | U::COPY_DST);
            }
            // The chunk's samples, first..=end, in the bindings.
            let range = |per: u64| {
                let offset = first * per * 4 / f.align * f.align;
                (offset, (end + 1) * per * 4 - offset)
            };
            let (points_at, points_bytes) = range(f.floats);
            let (spans_at, spans_bytes) = range(f.words);
            let params = Params {
                points_base: (points_at / 4) as u32,
                spans_base: (spans_at / 4) as u32,
                first: first as u32,
                pieces: p as u32,
                block: block as u32,
                blocks: blocks as u32,
                tiles_x,
                tiles_y,
                band,
                rows,
                budget: budget as u32,
                ..f.base
            };
            let group = |params: &Params, counts: &wgpu::Buffer, lists: &wgpu::Buffer| {
                let uniform = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("strokes params"),
                    contents: bytemuck::bytes_of(params),
                    usage: U::UNIFORM,
                });
                let part = |buffer, offset, size| {
                    wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                        buffer,
                        offset,
                        size: std::num::NonZeroU64::new(size),
                    })
                };
                let resources = [
                    uniform.as_entire_binding(),
                    part(f.points, points_at, points_bytes),
                    part(&f.spans.spans, spans_at, spans_bytes),
                    counts.as_entire_binding(),
                    lists.as_entire_binding(),
                    accum.as_entire_binding(),
                    state.as_entire_binding(),
                    pieces.as_entire_binding(),
                    owners.as_entire_binding(),
                ];
                let entries: Vec<_> = resources
                    .into_iter()
                    .enumerate()
                    .map(|(i, resource)| wgpu::BindGroupEntry {
                        binding: i as u32,
                        resource,
                    })
                    .collect();
                device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("strokes"),
                    layout: &self.layout,
                    entries: &entries,
                })
            };
            // Count, scan, and bring each tile's start back, with the overflow flag.
            let bins = group(&params, &counts, &lists);
            let mut encoder = device.create_command_encoder(&Default::default());
            encoder.clear_buffer(&counts, 0, Some(cells * 4));
            encoder.clear_buffer(&state, 0, Some((tiles + 2) * 4));
            let workgroups = (blocks.div_ceil(64) as u32, 1);
            dispatch(&mut encoder, &self.bin_count, &bins, workgroups);
            self.scan(device, &mut encoder, &counts, cells);
            dispatch(
                &mut encoder,
                &self.tile_starts,
                &bins,
                ((tiles + 1).div_ceil(64) as u32, 1),
            );
            encoder.copy_buffer_to_buffer(&state, 0, &readback, 0, (tiles + 2) * 4);
            let submitted = f.queue.submit([encoder.finish()]);
            let starts_back = read_words(device, submitted, &readback, tiles + 2)?;
            if starts_back[tiles as usize + 1] != 0 {
                if block == safe {
                    return Err(Error::gpu(format!(
                        "binding strokes into tiles: a block of {block} pieces ran past its \
                         loop budget of {budget} iterations"
                    )));
                }
                // A block ran past its budget: count again in blocks sized for the worst.
                block = safe;
                take = take.min(most_blocks * block);
                continue;
            }
            let total = u64::from(starts_back[tiles as usize]);
            if total > entries && p > 1 {
                // Too many entries for one binding: half the pieces, again.
                if front {
                    front_take = p / 2;
                } else {
                    take = p / 2;
                }
                continue;
            }
            if total == 0 {
                // Every piece fell on opaque tiles: nothing to scatter or composite.
                end = first;
                front = false;
                continue;
            }
            if lists.size() < total * 4 {
                lists = buffer(device, "tile lists", total * 4, U::STORAGE);
            }
            let longest = starts_back[..=tiles as usize]
                .windows(2)
                .map(|w| w[1] - w[0])
                .max()
                .unwrap_or(0);
            // Scatter, then composite slice by slice from each list's end.
            let slice = SLICE.min((entries / 64) as u32).max(1);
            let params = Params {
                slice_len: slice,
                ..params
            };
            let mut encoder = device.create_command_encoder(&Default::default());
            dispatch(
                &mut encoder,
                &self.bin_scatter,
                &group(&params, &counts, &lists),
                workgroups,
            );
            for s in 0..longest.div_ceil(slice) {
                let params = Params { slice: s, ..params };
                let raster = group(&params, &counts, &lists);
                dispatch(
                    &mut encoder,
                    &self.raster,
                    &raster,
                    (width.div_ceil(16), rows.div_ceil(16)),
                );
            }
            let flags = (tiles.div_ceil(64) as u32, 1);
            dispatch(&mut encoder, &self.tile_flags, &bins, flags);
            f.queue.submit([encoder.finish()]);
            end = first;
            front = false;
        }
        Ok(accum)
    }

    /// Records the exclusive prefix sum of the first `n` values of `data`: each level's
    /// blocks scanned with their sums written to the level above, up to one block, then
    /// each level's scanned sums added back from the top down.
    fn scan(
        &self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        data: &wgpu::Buffer,
        n: u64,
    ) {
        let levels: Vec<u64> = scan_levels(n as usize)
            .into_iter()
            .map(|l| l as u64)
            .collect();
        let block = SCAN_BLOCK as u64;
        let sums: Vec<wgpu::Buffer> = levels
            .iter()
            .map(|&len| {
                buffer(
                    device,
                    "block sums",
                    len.div_ceil(block) * 4,
                    wgpu::BufferUsages::STORAGE,
                )
            })
            .collect();
        let groups: Vec<_> = levels
            .iter()
            .enumerate()
            .map(|(i, &len)| {
                let uniform = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("scan params"),
                    contents: bytemuck::cast_slice(&[len as u32, 0, 0, 0]),
                    usage: wgpu::BufferUsages::UNIFORM,
                });
                let values = if i == 0 { data } else { &sums[i - 1] };
                let group = |pipeline: &wgpu::ComputePipeline| {
                    device.create_bind_group(&wgpu::BindGroupDescriptor {
                        label: Some("scan"),
                        layout: &pipeline.get_bind_group_layout(0),
                        entries: &[
                            wgpu::BindGroupEntry {
                                binding: 0,
                                resource: uniform.as_entire_binding(),
                            },
                            wgpu::BindGroupEntry {
                                binding: 1,
                                resource: values.as_entire_binding(),
                            },
                            wgpu::BindGroupEntry {
                                binding: 2,
                                resource: sums[i].as_entire_binding(),
                            },
                        ],
                    })
                };
                (
                    group(&self.scan_blocks),
                    group(&self.add_blocks),
                    len.div_ceil(block) as u32,
                )
            })
            .collect();
        for (scan, _, workgroups) in &groups {
            dispatch(encoder, &self.scan_blocks, scan, (*workgroups, 1));
        }
        for (_, add, workgroups) in groups.iter().rev().skip(1) {
            dispatch(encoder, &self.add_blocks, add, (*workgroups, 1));
        }
    }
}

/// Waits for `submitted` and reads the first `words` u32 of `buffer`.
fn read_words(
    device: &wgpu::Device,
    submitted: wgpu::SubmissionIndex,
    buffer: &wgpu::Buffer,
    words: u64,
) -> Result<Vec<u32>> {
    let (tx, rx) = std::sync::mpsc::channel();
    buffer.map_async(wgpu::MapMode::Read, ..words * 4, move |r| {
        let _ = tx.send(r);
    });
    device
        .poll(wgpu::PollType::Wait {
            submission_index: Some(submitted),
            timeout: None,
        })
        .map_err(|e| Error::gpu_from("waiting for the tile lists' sizes", e))?;
    match rx.recv() {
        Ok(Ok(())) => {}
        Ok(Err(e)) => return Err(Error::gpu_from("reading the tile lists' sizes", e)),
        Err(_) => {
            return Err(Error::gpu(
                "reading the tile lists' sizes: the mapping never finished",
            ));
        }
    }
    let words = {
        let view = buffer
            .get_mapped_range(..words * 4)
            .map_err(|e| Error::gpu_from("reading the tile lists' sizes", e))?;
        bytemuck::cast_slice(&view).to_vec()
    };
    buffer.unmap();
    Ok(words)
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
    /// The rasteriser.
    pub method: Method,
}

impl Default for Picture {
    fn default() -> Self {
        Picture {
            size: [1024, 1024],
            style: Style::default(),
            sampling: None,
            method: Method::Auto,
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
    let mut renderer = Renderer::new(gpu.device(), FORMAT)?;
    renderer.set_max_binding(gpu.settings.max_chunk_bytes);
    renderer.set_method(picture.method);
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
                gpu.queue(),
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
