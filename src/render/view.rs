//! How the data maps onto pixels ([`View`]) and how strokes look ([`Style`], [`Palette`]):
//! what both renderers take, the colours the CPU twin of `shaders/shared/palette.wgsl`.

use crate::error::{Error, Result};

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

/// How strokes look: [`Style::DEFAULT`], changed by the `with_*` methods, which refuse
/// what cannot be drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct Style {
    /// Positive and finite.
    pub(crate) line_width: f32,
    pub(crate) palette: Palette,
}

impl Default for Style {
    fn default() -> Self {
        Style::DEFAULT
    }
}

impl Style {
    /// [`LINE_WIDTH`] pixels, a colour per spline.
    pub const DEFAULT: Style = Style {
        line_width: LINE_WIDTH,
        palette: Palette::Hues,
    };

    /// This style with strokes `pixels` wide, refusing a width that is not positive and
    /// finite.
    pub fn with_line_width(self, pixels: f32) -> Result<Self> {
        if !(pixels > 0.0 && pixels.is_finite()) {
            return Err(Error::Invalid(format!(
                "line width {pixels}: expected a positive, finite number of pixels"
            )));
        }
        Ok(Style {
            line_width: pixels,
            ..self
        })
    }

    /// This style with `palette`'s colours.
    pub fn with_palette(self, palette: Palette) -> Self {
        Style { palette, ..self }
    }

    /// The stroke width in pixels.
    pub fn line_width(&self) -> f32 {
        self.line_width
    }

    /// The colours.
    pub fn palette(&self) -> &Palette {
        &self.palette
    }
}
