//! `hermite bench --sweep`.

use std::process::ExitCode;
use std::time::Instant;

use hermite::{ChunkOut, Derivatives, Layout, Result, Sampling};

use crate::cli::random;
use hermite::testing::report::{Adapter, Host, VERSION};

use super::measure::{gpu, median};
use super::options::{Backends, Options};

/// Peak resident memory of this process so far (`VmHWM`), in bytes, where Linux reports it.
pub(super) fn peak_memory() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    Some(line.split_whitespace().nth(1)?.parse::<u64>().ok()? * 1024)
}

pub(super) fn sweep(o: &Options) -> Result<ExitCode> {
    let per_spline = (o.points - 1) * o.samples as usize + 1;
    let gpu = if o.backend == Backends::Cpu {
        None
    } else {
        Some(gpu(o)?)
    };
    let sampling = Sampling::per_segment(o.samples);
    let mut buffer = Vec::new();
    if !o.json {
        println!("total samples  backend  seconds  M samples/s  ns/sample  peak memory MB");
    }
    for exp in 5..=9 {
        let splines = (10usize.pow(exp) / per_spline).max(1);
        let curves = hermite::solve(random::uniform(o.dim, splines, o.points, exp.into()));
        let total = Layout::new(&curves, &sampling, Derivatives::None)?.len();
        let mut rows = Vec::new();
        if o.backend != Backends::Gpu {
            let mut consume = |c: &ChunkOut<'_>| {
                std::hint::black_box(c.points);
                Ok(())
            };
            hermite::cpu::stream(&curves, &sampling, Derivatives::None, &mut consume)?;
            let d = median(o.runs, || {
                let t = Instant::now();
                hermite::cpu::stream(&curves, &sampling, Derivatives::None, &mut consume)?;
                Ok(t.elapsed())
            })?;
            rows.push(("cpu", d));
        }
        if let Some(gpu) = &gpu {
            let mut copy = |c: &ChunkOut<'_>| {
                let n = c.points.len();
                buffer.resize(buffer.len().max(n), 0.0);
                buffer[..n].copy_from_slice(c.points);
                Ok(())
            };
            gpu.stream(&curves, &sampling, Derivatives::None, &mut copy)?;
            let d = median(o.runs, || {
                let t = Instant::now();
                gpu.stream(&curves, &sampling, Derivatives::None, &mut copy)?;
                Ok(t.elapsed())
            })?;
            rows.push(("gpu", d));
        }
        let peak = peak_memory().map_or(f64::NAN, |b| b as f64 / 1e6);
        for (backend, d) in rows {
            let s = d.as_secs_f64();
            if o.json {
                println!(
                    "{}",
                    serde_json::json!({"sweep": true, "backend": backend, "samples": total, "seconds": s,
                        "hermite_version": VERSION, "host": Host::here(),
                        "adapter": (backend == "gpu").then(|| gpu.as_ref().map(|g| Adapter::of(g.info()))).flatten(),
                        "samples_per_s": total as f64 / s, "peak_memory_bytes": peak * 1e6})
                );
            } else {
                println!(
                    "{total:>13}  {backend:>7}  {s:7.3}  {:11.0}  {:9.2}  {peak:14.0}",
                    total as f64 / s / 1e6,
                    s * 1e9 / total as f64
                );
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}
