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
//!
//! What it shares with the CPU renderer ([`Picture`], [`Style`], [`View`], [`Image`], ...)
//! is in [`crate::render`]. The files, each using only those before it: `view.rs`
//! (`ViewStyle`, the shaders' twin of a view and a style) ← `spans.rs` ([`Spans`]) ←
//! `draw.rs` ([`Draw`], one draw's context) ← `triangles.rs` (`shaders/render.wgsl`),
//! `tiles.rs` (`shaders/raster.wgsl`, `shaders/resolve.wgsl`) ← `target.rs` ([`Target`],
//! [`Image`]) ← this file ([`Renderer`] and its choice, [`Canvas`], [`render`]).

mod draw;
mod spans;
mod target;
mod tiles;
mod triangles;
mod view;

pub use draw::Draw;
pub use spans::Spans;
pub use target::{FORMAT, Target, check_size};

// What both renderers share, where they have always been named.
pub use crate::render::{
    DENSE, Image, LINE_WIDTH, MARGIN, Method, Palette, Picture, Style, TOLERANCE_PX, View,
    sampling_for, view_of,
};

use super::Gpu;
use crate::curves::Curves;
use crate::error::Result;
use crate::sampling::{Derivatives, Layout};
use tiles::Tiles;
use triangles::Triangles;

/// How a [`Renderer`] draws: [`RendererOptions::DEFAULT`], changed by the `with_*`
/// methods; [`Renderer::new`] refuses what its device cannot draw.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub struct RendererOptions {
    method: Method,
    max_binding: Option<u64>,
}

impl Default for RendererOptions {
    fn default() -> Self {
        RendererOptions::DEFAULT
    }
}

impl RendererOptions {
    /// [`Method::Auto`], bindings as large as the device allows.
    pub const DEFAULT: RendererOptions = RendererOptions {
        method: Method::Auto,
        max_binding: None,
    };

    /// These options drawing by `method`.
    pub fn with_method(self, method: Method) -> Self {
        RendererOptions { method, ..self }
    }

    /// These options capping every storage binding the tile rasteriser makes at `bytes`
    /// (below the device's own limit), so that small batches take several chunks, bands
    /// and slices: for tests. [`Renderer::new`] refuses a cap below a kilobyte past the
    /// device's storage offset alignment.
    pub fn with_max_binding(self, bytes: u64) -> Self {
        RendererOptions {
            max_binding: Some(bytes),
            ..self
        }
    }
}

/// Draws polylines of samples that are on the device as anti-aliased strokes into a
/// texture view of the format it was made for, by triangles or by tiles ([`Method`]).
#[derive(Debug)]
pub struct Renderer {
    triangles: Triangles,
    tiles: Tiles,
    options: RendererOptions,
}

impl Renderer {
    /// The pipelines for targets of `format` on `device` (a `Gpu`'s, or the caller's own),
    /// drawing as `options` say.
    pub fn new(
        device: &wgpu::Device,
        format: wgpu::TextureFormat,
        options: &RendererOptions,
    ) -> Result<Self> {
        if let Some(bytes) = options.max_binding {
            tiles::check_binding(device, bytes)?;
        }
        // In a browser a scope's error can only be awaited: there the pipelines' errors go
        // to the device's uncaptured-error handler (a `Gpu`'s records them as faults,
        // reported by its next call).
        #[cfg(not(target_arch = "wasm32"))]
        let validation = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let renderer = Renderer {
            triangles: Triangles::new(device, format),
            tiles: Tiles::new(device, format),
            options: *options,
        };
        #[cfg(not(target_arch = "wasm32"))]
        if let Some(e) = super::device::block_on(validation.pop()) {
            return Err(crate::Error::gpu_from("creating the render pipelines", e));
        }
        Ok(renderer)
    }

    /// Draws the polylines of `draw.points` into `draw.target` (see [`Draw`]). The pass
    /// that puts the strokes on the target is recorded into `encoder`, for the caller to
    /// submit; tiles also submit their binning and compositing on `draw.queue` during the
    /// call, with a small readback per chunk of the batch to size its lists.
    pub fn draw(&self, encoder: &mut wgpu::CommandEncoder, draw: &Draw<'_>) -> Result<()> {
        draw.check()?;
        let tiles = match self.options.method {
            Method::Auto => draw.spans.cover(draw.view, draw.style) >= DENSE,
            Method::Triangles => false,
            Method::Tiles => true,
        };
        if tiles {
            self.tiles.draw(encoder, draw, self.options.max_binding)
        } else {
            self.triangles.draw(encoder, draw)
        }
    }
}

/// Draws `curves` as [`Picture`] says, on a white background: evaluated on the device
/// into a [`Resident`](super::Resident), drawn from there in one draw call, read back once.
pub fn render(gpu: &Gpu, curves: &Curves, picture: &Picture) -> Result<Image> {
    check_size(picture.size, gpu.limits())?;
    let view = view_of(curves, picture.size);
    let sampling = picture
        .sampling
        .clone()
        .unwrap_or_else(|| sampling_for(&view));
    sampling.validate()?;
    let resident = gpu.evaluate_resident(curves, &sampling, Derivatives::None)?;
    let mut options = RendererOptions::DEFAULT.with_method(picture.method);
    if let Some(bytes) = gpu.settings.max_chunk_bytes {
        options = options.with_max_binding(bytes);
    }
    let renderer = Renderer::new(gpu.device(), FORMAT, &options)?;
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
            let draw = Draw {
                device: gpu.device(),
                queue: gpu.queue(),
                target: &self.target.view,
                clear: Some(wgpu::Color::WHITE),
                points,
                spans: &self.spans,
                view,
                style,
            };
            renderer.draw(&mut encoder, &draw)?;
            let buffer = self.target.copy(gpu, &mut encoder);
            gpu.queue().submit([encoder.finish()]);
            Ok(buffer)
        })?;
        self.target.read(gpu, &buffer)
    }
}
