//! Where the samples go: S per segment plus each spline's final knot, in one flat f32
//! array with an offsets table; and the size checks made before anything is allocated.

use crate::curves::Curves;
use crate::error::{Error, Result};

/// Sampled positions (and optionally first derivatives) of every spline, f32.
///
/// Spline `s` has samples `offsets[s]..offsets[s + 1]`; sample `i` has coordinates
/// `points[i * dim..][..dim]`. A spline of `m` segments has `m·S + 1` samples: `S` per
/// segment at `u = j / S`, then its final knot.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Samples {
    /// Coordinates per sample.
    pub dim: usize,
    /// Start of each spline's samples, and the total at the end.
    pub offsets: Vec<usize>,
    /// Positions, `dim` per sample.
    pub points: Vec<f32>,
    /// First derivatives with respect to the knot parameter, when asked for.
    pub derivatives: Option<Vec<f32>>,
}

impl Samples {
    /// Total samples.
    pub fn len(&self) -> usize {
        self.offsets.last().copied().unwrap_or(0)
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The positions of spline `s`.
    pub fn spline(&self, s: usize) -> &[f32] {
        &self.points[self.offsets[s] * self.dim..self.offsets[s + 1] * self.dim]
    }

    /// Copies a chunk of results into place.
    pub fn store(&mut self, chunk: &ChunkOut<'_>) {
        let range = chunk.samples.start * self.dim..chunk.samples.end * self.dim;
        parallel_copy(&mut self.points[range.clone()], chunk.points);
        if let (Some(d), Some(src)) = (self.derivatives.as_mut(), chunk.derivatives) {
            parallel_copy(&mut d[range], src);
        }
    }

    /// Zero-filled samples laid out for `curves`, refused when they would not fit in memory.
    pub fn zeroed(curves: &Curves, samples_per_segment: u32, derivatives: bool) -> Result<Self> {
        let offsets = sample_offsets(curves, samples_per_segment)?;
        let total = offsets.last().copied().unwrap_or(0);
        let floats = total * curves.dim();
        ensure_fits(
            "the samples",
            floats as u128 * 4 * (1 + u128::from(derivatives)),
        )?;
        Ok(Samples {
            dim: curves.dim(),
            offsets,
            points: vec![0.0; floats],
            derivatives: derivatives.then(|| vec![0.0; floats]),
        })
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

/// One chunk of results, handed to a caller's sink in order by the streaming evaluators
/// (`Gpu::evaluate_chunks`, `cpu::evaluate_chunks`).
pub struct ChunkOut<'a> {
    /// The chunk's range of the batch's samples.
    pub samples: std::ops::Range<usize>,
    /// Positions, `dim` per sample.
    pub points: &'a [f32],
    /// Derivatives, when asked for.
    pub derivatives: Option<&'a [f32]>,
}

/// Checks `samples_per_segment` and returns where each spline's samples start (and the
/// total at the end), refusing totals that overflow or could never fit in memory.
pub fn sample_offsets(curves: &Curves, samples_per_segment: u32) -> Result<Vec<usize>> {
    if samples_per_segment == 0 {
        return Err(Error::Invalid(
            "samples per segment must be at least 1".into(),
        ));
    }
    let s = u128::from(samples_per_segment);
    let mut total: u128 = 0;
    let mut offsets = Vec::with_capacity(curves.len() + 1);
    offsets.push(0);
    for spline in 0..curves.len() {
        total += curves.segments(spline) as u128 * s + 1;
        let bytes = total * curves.dim() as u128 * 4;
        if bytes > isize::MAX as u128 {
            return Err(Error::TooLarge {
                what: format!("{samples_per_segment} samples per segment"),
                bytes,
            });
        }
        offsets.push(total as usize);
    }
    Ok(offsets)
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

/// The knot parameter `t` of every sample of spline `s`, with the segment it lies in:
/// `x_k + j·h_k/S` for `j = 0..S` of each segment `k`, then the final knot.
pub fn parameters(
    curves: &Curves,
    s: usize,
    samples_per_segment: u32,
) -> impl Iterator<Item = (usize, f64)> + '_ {
    let x = curves.knots(s);
    let count = (x.len() - 1) * samples_per_segment as usize + 1;
    (0..count).map(move |i| parameter(x, i, samples_per_segment as usize))
}

/// Sample `i` of a spline with knots `x`: (its segment, its knot parameter).
pub fn parameter(x: &[f64], i: usize, per: usize) -> (usize, f64) {
    let segments = x.len() - 1;
    if i >= segments * per {
        return (segments - 1, x[segments]);
    }
    let (k, j) = (i / per, i % per);
    (k, x[k] + j as f64 * (x[k + 1] - x[k]) / per as f64)
}
