//! Drawing splines as anti-aliased strokes: what the two renderers share — [`Picture`] (size,
//! [`Style`], sampling, [`Method`]), [`View`] (data to pixels), [`Palette`], [`Image`] —
//! and the CPU renderer ([`cpu`]), the twin of the GPU's tile rasteriser
//! (`gpu::render`), which draws the same picture without a GPU.
//!
//! The files, each using only those before it: `view.rs` ([`View`], [`Style`],
//! [`Palette`]: the CPU twin of `shaders/shared/palette.wgsl`) ← this file ← `cpu.rs`.

pub mod cpu;
mod view;

pub use view::{LINE_WIDTH, Palette, Style, View};

use crate::curves::Curves;
use crate::error::{Error, Result};
use crate::sampling::Sampling;

/// The margin a picture leaves around the batch's bounding box, on each side, as a
/// fraction of the picture's size.
pub const MARGIN: f64 = 0.05;

/// The polyline's largest distance from the curve, in pixels, when the renderer chooses
/// the sampling.
pub const TOLERANCE_PX: f64 = 0.25;

/// How the GPU renderer rasterises (`gpu::render::Renderer`); the CPU renderer draws
/// the tiles' picture whichever is asked for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Method {
    /// [`Method::Tiles`] where the strokes cover the picture [`DENSE`] times over or more
    /// (`gpu::render::Spans::cover`), else [`Method::Triangles`].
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
/// with tiles (measured on lavapipe with `hermite bench --render`).
pub const DENSE: f64 = 40.0;

/// What a renderer draws (`gpu::render::render`, [`cpu::render`]): [`Picture::DEFAULT`], changed by the `with_*` methods, which
/// refuse what cannot be drawn on any device.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct Picture {
    pub(crate) size: [u32; 2],
    pub(crate) style: Style,
    /// `None` samples within [`TOLERANCE_PX`] of the curve, in pixels.
    pub(crate) sampling: Option<Sampling>,
    pub(crate) method: Method,
}

impl Default for Picture {
    fn default() -> Self {
        Picture::DEFAULT
    }
}

impl Picture {
    /// 1024 × 1024 pixels, [`Style::DEFAULT`], samples within [`TOLERANCE_PX`],
    /// [`Method::Auto`].
    pub const DEFAULT: Picture = Picture {
        size: [1024, 1024],
        style: Style::DEFAULT,
        sampling: None,
        method: Method::Auto,
    };

    /// This picture at `size` pixels, refusing a side of 0 (a device refuses sides past
    /// its `max_texture_dimension_2d` when drawing).
    pub fn with_size(self, size: [u32; 2]) -> Result<Self> {
        if size.contains(&0) {
            return Err(Error::Invalid(format!(
                "picture size {}x{}: each side must be at least 1 pixel",
                size[0], size[1]
            )));
        }
        Ok(Picture { size, ..self })
    }

    /// This picture with `style`.
    pub fn with_style(self, style: Style) -> Self {
        Picture { style, ..self }
    }

    /// This picture sampled by `sampling` rather than within [`TOLERANCE_PX`], refusing a
    /// sampling that gives no samples.
    pub fn with_sampling(self, sampling: Sampling) -> Result<Self> {
        sampling.validate()?;
        Ok(Picture {
            sampling: Some(sampling),
            ..self
        })
    }

    /// This picture drawn by `method`.
    pub fn with_method(self, method: Method) -> Self {
        Picture { method, ..self }
    }

    /// Width and height in pixels.
    pub fn size(&self) -> [u32; 2] {
        self.size
    }

    /// How the strokes look.
    pub fn style(&self) -> &Style {
        &self.style
    }

    /// How the GPU rasterises.
    pub fn method(&self) -> Method {
        self.method
    }

    /// The sampling asked for; `None` samples within [`TOLERANCE_PX`] of the curve.
    pub fn sampling(&self) -> Option<&Sampling> {
        self.sampling.as_ref()
    }
}

/// The view a picture uses for `curves` at `size`: their exact bounding box
/// ([`Curves::bounds_xy`]) fitted with [`MARGIN`] on each side.
pub fn view_of(curves: &Curves, size: [u32; 2]) -> View {
    let (lo, hi) = curves.bounds_xy();
    View::fit(lo, hi, size, MARGIN)
}

/// The sampling a picture uses by default: within [`TOLERANCE_PX`] of the curve at
/// `view`'s scale.
pub fn sampling_for(view: &View) -> Sampling {
    Sampling::Tolerance(TOLERANCE_PX / view.scale)
}

/// A picture drawn (and, from the GPU, read back): RGBA8, straight alpha, rows top to bottom.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Image {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height * 4` bytes.
    pub rgba: Vec<u8>,
}
