//! How the benchmark times: medians of interleaved runs, ratios with their spread, the
//! CPU store ceiling, the GPU as the options ask for it.

use std::time::{Duration, Instant};

use rayon::prelude::*;

use hermite::gpu::{Gpu, GpuOptions};
use hermite::{ChunkOut, Curves, Derivatives, Result, Sampling};

use super::options::Options;

/// The GPU, with the chunk size asked for.
pub(super) fn gpu(o: &Options) -> Result<Gpu> {
    let mut options = GpuOptions::from_env()?;
    if let Some(mib) = o.chunk_mib {
        options = options.with_max_chunk_bytes(mib.max(1).saturating_mul(1 << 20))?;
    }
    if let Some(shape) = o.shape {
        options = options.with_shape(shape);
    }
    if let Some(transfer) = o.transfer {
        options = options.with_transfer(transfer);
    }
    Gpu::with_options(&options)
}

/// The median of `runs` timings of `f`.
pub(super) fn median(runs: usize, mut f: impl FnMut() -> Result<Duration>) -> Result<Duration> {
    medians(runs, |_| f()).map(|[d]| d)
}

/// Medians of N measurements taken in turn, run after run ([`interleaved`]).
pub(super) fn medians<const N: usize>(
    runs: usize,
    f: impl FnMut(usize) -> Result<Duration>,
) -> Result<[Duration; N]> {
    Ok(interleaved(runs, f)?.map(|t| middle(&t)))
}

/// N measurements taken in turn, run after run (`f(i)` takes measurement `i`), so that the
/// shared machine's drift hits each alike and their ratios stay fair: every run's times.
pub(super) fn interleaved<const N: usize>(
    runs: usize,
    mut f: impl FnMut(usize) -> Result<Duration>,
) -> Result<[Vec<Duration>; N]> {
    let mut times: [Vec<Duration>; N] = std::array::from_fn(|_| Vec::new());
    let runs = runs.max(1);
    let progress = crate::cli::progress::bar((runs * N) as u64, "measurements", true);
    for run in 0..runs {
        progress.set_message(format!("bench run {} of {runs}", run + 1));
        for (i, t) in times.iter_mut().enumerate() {
            t.push(f(i)?);
            progress.inc(1);
        }
    }
    Ok(times)
}

/// The median of some times.
pub(super) fn middle(times: &[Duration]) -> Duration {
    let mut t = times.to_vec();
    t.sort();
    t[t.len() / 2]
}

/// A ratio of two measurements taken in the same runs (a ceiling's time over a kernel's):
/// the median of the runs' ratios, and their spread (half the interquartile range over
/// the median; 0 for a single run), which `--compare` reads as the noise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Ratio {
    pub(super) median: f64,
    pub(super) spread: f64,
}

impl Ratio {
    pub(super) fn of(numerator: &[Duration], denominator: &[Duration]) -> Self {
        let mut r: Vec<f64> = numerator
            .iter()
            .zip(denominator)
            .map(|(n, d)| n.as_secs_f64() / d.as_secs_f64())
            .collect();
        r.sort_by(f64::total_cmp);
        let n = r.len();
        let median = r[n / 2];
        Ratio {
            median,
            spread: (r[(3 * n) / 4] - r[n / 4]) / 2.0 / median,
        }
    }
}

pub(super) fn time(f: impl FnOnce()) -> Duration {
    let t = Instant::now();
    f();
    t.elapsed()
}

/// A plain parallel store loop over `out` (the memory-write ceiling).
pub(super) fn store_loop(out: &mut [f32]) {
    out.par_chunks_mut(1 << 16)
        .enumerate()
        .for_each(|(i, c)| c.fill(i as f32));
}

/// The device's samples of `curves`, streamed into `out` (grown to fit, then written in place).
pub(super) fn stream_into(
    out: &mut Vec<f32>,
    gpu: &Gpu,
    curves: &Curves,
    sampling: &Sampling,
) -> Result<()> {
    let dim = curves.dim();
    let mut copy = |chunk: &ChunkOut<'_>| {
        let range = chunk.samples.start * dim..chunk.samples.end * dim;
        if out.len() < range.end {
            out.resize(range.end, 0.0);
        }
        hermite::testing::parallel_copy(&mut out[range], chunk.points);
        Ok(())
    };
    gpu.stream(curves, sampling, Derivatives::None, &mut copy)
        .map(|_| ())
}
