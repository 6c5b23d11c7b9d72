//! Per sample, which spline it belongs to ([`Spans`]): what a [`super::Renderer`] needs
//! besides the positions.

use wgpu::util::DeviceExt;

use super::view::{Style, View};
use crate::curves::Curves;
use crate::error::{Error, Result};
use crate::sampling::Layout;

/// The top bits of a sample's span word: the last and the first sample of its spline (as
/// `LAST` and `FIRST` in the shader). The other bits are the spline's index.
const LAST: u32 = 1 << 31;
const FIRST: u32 = 1 << 30;

/// What a [`Renderer`](super::Renderer) needs besides the positions, made once per [`Layout`]: per sample
/// a span word, its spline's index with a bit on each spline's first sample and one on its
/// last (so that no segment joins two splines, and each spline gets its colour, in one
/// draw); for 1-D splines each word goes beside the sample's knot parameter, the graph's
/// abscissa.
#[derive(Debug)]
pub struct Spans {
    /// `u32` per sample; for dim 1, `(f32 t, u32 span)` per sample.
    pub(super) spans: wgpu::Buffer,
    /// The control polygons' length, in data units of the drawn plane.
    length: f64,
    /// Samples, and coordinates per sample.
    pub(super) samples: usize,
    pub(super) dim: usize,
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
