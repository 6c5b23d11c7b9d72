//! Evaluated samples: [`Samples`] in memory and the [`Sink`] that evaluators stream
//! [`ChunkOut`]s into.

use crate::error::Result;
use crate::memory::{ensure_fits, parallel_copy, zeroed_vec};
use crate::sampling::Layout;

/// Sampled positions (and derivatives, when asked for) of every spline, laid out by
/// `layout`: sample `i` has coordinates `points[i * dim..][..dim]`. `T` is `f32` for the
/// evaluators' output and `f64` for the reference ([`crate::cpu::reference`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Samples<T = f32> {
    /// Where each spline's samples are, and how they were taken.
    pub layout: Layout,
    /// Positions, `dim` per sample.
    pub points: Vec<T>,
    /// First derivatives with respect to the knot parameter, when the layout has them.
    pub derivatives: Option<Vec<T>>,
    /// Second derivatives with respect to the knot parameter, when the layout has them.
    pub second_derivatives: Option<Vec<T>>,
}

impl<T: Copy + Default> Samples<T> {
    /// Zero-filled samples for `layout`, refused when they would not fit in memory.
    pub fn zeroed(layout: Layout) -> Result<Self> {
        let floats = layout.floats();
        let d = layout.derivatives;
        ensure_fits(
            "the samples",
            floats as u128 * size_of::<T>() as u128 * d.arrays() as u128,
        )?;
        Ok(Samples {
            points: zeroed_vec(floats),
            derivatives: d.first().then(|| zeroed_vec(floats)),
            second_derivatives: d.second().then(|| zeroed_vec(floats)),
            layout,
        })
    }
}

impl<T> Samples<T> {
    /// Total samples.
    pub fn len(&self) -> usize {
        self.layout.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.layout.is_empty()
    }

    /// Coordinates per sample.
    pub fn dim(&self) -> usize {
        self.layout.dim
    }

    /// The positions of spline `s`.
    pub fn spline(&self, s: usize) -> &[T] {
        let r = self.layout.spline(s);
        &self.points[r.start * self.layout.dim..r.end * self.layout.dim]
    }
}

impl Samples {
    /// Copies a chunk of results into place.
    pub fn store(&mut self, chunk: &ChunkOut<'_>) {
        let dim = self.layout.dim;
        let range = chunk.samples.start * dim..chunk.samples.end * dim;
        parallel_copy(&mut self.points[range.clone()], chunk.points);
        if let (Some(d), Some(src)) = (self.derivatives.as_mut(), chunk.derivatives) {
            parallel_copy(&mut d[range.clone()], src);
        }
        if let (Some(d), Some(src)) = (self.second_derivatives.as_mut(), chunk.second_derivatives) {
            parallel_copy(&mut d[range], src);
        }
    }
}

/// A sample's number: `f32` (what the evaluators write) or `f64` (the reference).
pub trait Value: bytemuck::Pod + Default + Send + Sync + std::fmt::Display + PartialEq {
    /// NumPy's name for it: `<f4` or `<f8`.
    const NPY: &'static str;
    /// Whether it is NaN.
    fn nan(self) -> bool;
    /// Whether it is neither infinite nor NaN.
    fn finite(self) -> bool;
}

impl Value for f32 {
    const NPY: &'static str = "<f4";
    fn nan(self) -> bool {
        self.is_nan()
    }
    fn finite(self) -> bool {
        self.is_finite()
    }
}

impl Value for f64 {
    const NPY: &'static str = "<f8";
    fn nan(self) -> bool {
        self.is_nan()
    }
    fn finite(self) -> bool {
        self.is_finite()
    }
}

/// One chunk of results: a contiguous range of the layout's samples, handed to a
/// [`Sink`] in order by the streaming evaluators (`f32`; `f64` from
/// [`crate::cpu::stream_reference`]).
pub struct ChunkOut<'a, T = f32> {
    /// The chunk's range of the batch's samples.
    pub samples: std::ops::Range<usize>,
    /// Positions, `dim` per sample.
    pub points: &'a [T],
    /// First derivatives, when the layout has them.
    pub derivatives: Option<&'a [T]>,
    /// Second derivatives, when the layout has them.
    pub second_derivatives: Option<&'a [T]>,
}

/// Where an evaluator's results go: told the layout once, then given every chunk in
/// order. The writers of `io`, the in-memory [`Samples`] and any closure taking
/// `&ChunkOut` are sinks.
pub trait Sink<T = f32> {
    /// Called once, before the first chunk, with the layout of everything that follows.
    fn begin(&mut self, layout: &Layout) -> Result<()> {
        let _ = layout;
        Ok(())
    }

    /// Called with each chunk, in order of its samples.
    fn chunk(&mut self, chunk: &ChunkOut<'_, T>) -> Result<()>;
}

impl<T, F: FnMut(&ChunkOut<'_, T>) -> Result<()>> Sink<T> for F {
    fn chunk(&mut self, chunk: &ChunkOut<'_, T>) -> Result<()> {
        self(chunk)
    }
}

/// Collects streamed chunks into [`Samples`].
#[derive(Default)]
pub(crate) struct Collect(pub(crate) Option<Samples>);

impl Sink for Collect {
    fn begin(&mut self, layout: &Layout) -> Result<()> {
        self.0 = Some(Samples::zeroed(layout.clone())?);
        Ok(())
    }

    fn chunk(&mut self, chunk: &ChunkOut<'_>) -> Result<()> {
        self.0.as_mut().expect("begin comes first").store(chunk);
        Ok(())
    }
}

impl Collect {
    /// The samples collected (an evaluator always calls `begin`).
    pub(crate) fn into_samples(self) -> Samples {
        self.0.expect("the evaluator called begin")
    }
}
