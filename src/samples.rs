//! Evaluated samples: [`Samples`] in memory, the [`Sink`] that evaluators stream
//! [`ChunkOut`]s into, and the size checks made before anything is allocated.

use crate::error::{Error, Result};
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

/// `n` zeros, in memory the kernel is asked to back with transparent huge pages before
/// any of it is touched: where they are given only on request (Linux's `madvise` mode, a
/// common default), writing a large output then takes a page fault per 2 MiB rather than
/// per 4 KiB (about 15 % of placing by tolerance at 1e-4 on the benchmark batch).
pub fn zeroed_vec<T: Clone + Default>(n: usize) -> Vec<T> {
    let v = vec![T::default(); n];
    advise_huge_pages(&v);
    v
}

#[cfg(target_os = "linux")]
#[allow(unsafe_code)]
fn advise_huge_pages<T>(v: &[T]) {
    const HUGE: usize = 2 << 20;
    let start = v.as_ptr() as usize;
    let (first, end) = (
        start.next_multiple_of(HUGE),
        (start + size_of_val(v)) / HUGE * HUGE,
    );
    if first < end {
        // SAFETY: advice on whole pages inside `v`'s allocation, which is live; it changes
        // no contents, and where it fails (ignored) the pages stay as they were.
        unsafe {
            libc::madvise(first as *mut libc::c_void, end - first, libc::MADV_HUGEPAGE);
        }
    }
}

#[cfg(not(target_os = "linux"))]
fn advise_huge_pages<T>(_: &[T]) {}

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

/// Copies `src` into `dst` on every core, one piece per thread, so that each `memcpy` is
/// large enough for the C library to use streaming (non-temporal) stores, which skip
/// reading the destination first.
pub fn parallel_copy(dst: &mut [f32], src: &[f32]) {
    use rayon::prelude::*;
    let piece = dst
        .len()
        .div_ceil(rayon::current_num_threads())
        .max(1 << 16);
    dst.par_chunks_mut(piece)
        .zip(src.par_chunks(piece))
        .for_each(|(d, s)| d.copy_from_slice(s));
}

/// Refuses an allocation of `bytes` larger than the memory this machine has free.
pub fn ensure_fits(what: &str, bytes: u128) -> Result<()> {
    let limit = available_memory().unwrap_or(isize::MAX as u64);
    if bytes > u128::from(limit) {
        return Err(Error::TooLarge {
            what: format!("{what} (only {limit} bytes of memory are available)"),
            bytes,
        });
    }
    Ok(())
}

/// `MemAvailable` from `/proc/meminfo`, in bytes, where the system reports it.
fn available_memory() -> Option<u64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}
