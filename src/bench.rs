//! `hermite bench`: every phase timed against ceilings measured in the same run — a plain
//! CPU store loop writing the same output (memory-write ceiling) and, for the GPU, the
//! `store_only` kernel writing the same output with the same dispatch shape.

use std::process::ExitCode;
use std::time::{Duration, Instant};

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::gpu::{Gpu, Kernel};
use crate::samples::sample_offsets;

/// Options of `hermite bench`.
#[derive(Debug, Clone, clap::Args)]
pub struct Options {
    /// Splines in the batch.
    #[arg(long, default_value_t = 100_000)]
    pub splines: usize,
    /// Points per spline.
    #[arg(long, default_value_t = 16)]
    pub points: usize,
    /// Samples per segment.
    #[arg(long, default_value_t = 32)]
    pub samples: u32,
    /// Coordinates per point (1 to 4).
    #[arg(long, default_value_t = 2)]
    pub dim: usize,
    /// Which backends to measure.
    #[arg(long, value_enum, default_value_t = Which::Both)]
    pub backend: Which,
    /// Runs per figure (the median is reported).
    #[arg(long, default_value_t = 5)]
    pub runs: usize,
    /// One JSON object per backend instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Sweep total samples from 1e5 to 1e9, streaming chunk by chunk (bounded memory).
    #[arg(long)]
    pub sweep: bool,
    /// GPU chunk size in MiB of output (default: the adapter's binding limit).
    #[arg(long, value_name = "MIB")]
    pub chunk_mib: Option<u64>,
}

/// `--backend` of `hermite bench`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Which {
    /// The GPU only.
    Gpu,
    /// The CPU only.
    Cpu,
    /// Both, side by side.
    Both,
}

/// The GPU, with the chunk size asked for.
fn gpu(o: &Options) -> Result<Gpu> {
    let mut gpu = Gpu::new()?;
    if let Some(mib) = o.chunk_mib {
        gpu.set_max_chunk_bytes(Some(mib.max(1).saturating_mul(1 << 20)));
    }
    Ok(gpu)
}

/// The median of `runs` timings of `f`.
fn median(runs: usize, mut f: impl FnMut() -> Result<Duration>) -> Result<Duration> {
    medians(runs, |_| f()).map(|[d]| d)
}

/// Medians of N measurements taken in turn, run after run (`f(i)` takes measurement `i`), so
/// that the shared machine's drift hits each alike and their ratios stay fair.
fn medians<const N: usize>(
    runs: usize,
    mut f: impl FnMut(usize) -> Result<Duration>,
) -> Result<[Duration; N]> {
    let mut times: [Vec<Duration>; N] = std::array::from_fn(|_| Vec::new());
    for _ in 0..runs.max(1) {
        for (i, t) in times.iter_mut().enumerate() {
            t.push(f(i)?);
        }
    }
    Ok(times.map(|mut t| {
        t.sort();
        t[t.len() / 2]
    }))
}

fn time(f: impl FnOnce()) -> Duration {
    let t = Instant::now();
    f();
    t.elapsed()
}

/// A plain parallel store loop over `out` (the memory-write ceiling).
fn store_loop(out: &mut [f32]) {
    out.par_chunks_mut(1 << 16)
        .enumerate()
        .for_each(|(i, c)| c.fill(i as f32));
}

/// The figures of one backend.
#[derive(Debug, Clone, serde::Serialize)]
struct Figures {
    /// "cpu" or "gpu".
    backend: &'static str,
    /// What ran it: the adapter, or the CPU's thread count.
    device: String,
    splines: usize,
    points: usize,
    samples_per_segment: u32,
    dim: usize,
    samples: usize,
    output_bytes: usize,
    /// The solve reusing the memory of the previous result (steady state).
    solve_s: f64,
    solve_knots_per_s: f64,
    /// The solve into freshly allocated memory (page faults included).
    solve_fresh_memory_s: f64,
    solve_fresh_memory_knots_per_s: f64,
    /// Measured in the same run: the plain CPU store loop into touched memory.
    cpu_store_ceiling_samples_per_s: f64,
    /// GPU only: the store-only kernel, same output, same dispatch shape.
    gpu_store_ceiling_samples_per_s: Option<f64>,
    /// GPU: packing control data into f32 tables and handing them to the device.
    upload_s: Option<f64>,
    /// GPU: of which packing.
    pack_s: Option<f64>,
    /// GPU: time the CPU spent waiting for the device (the rest overlaps).
    wait_s: Option<f64>,
    kernel_s: f64,
    kernel_samples_per_s: f64,
    readback_s: Option<f64>,
    end_to_end_s: f64,
    end_to_end_samples_per_s: f64,
    end_to_end_gb_per_s: f64,
    kernel_fraction_of_ceiling: f64,
    end_to_end_fraction_of_ceiling: f64,
    /// CPU only: the same evaluation into freshly allocated memory (page faults included).
    fresh_memory_samples_per_s: Option<f64>,
    chunks: usize,
    /// GPU only: the output bytes of the largest chunk.
    chunk_bytes: Option<u64>,
}

/// Runs the benchmark.
pub fn run(o: &Options) -> Result<ExitCode> {
    if o.points < 2 || o.samples == 0 || o.splines == 0 || !(1..=4).contains(&o.dim) {
        return Err(Error::Invalid(
            "bench needs --points >= 2, --samples >= 1, --splines >= 1 and --dim 1 to 4".into(),
        ));
    }
    if o.sweep {
        return sweep(o);
    }
    let batch = crate::random::uniform(o.dim, o.splines, o.points, 1);
    let knots = batch.total_points();
    let fresh = median(o.runs, || {
        let b = batch.clone();
        let t = Instant::now();
        let c = crate::solve(b);
        let d = t.elapsed();
        drop(c);
        Ok(d)
    })?;
    // Steady state: a caller solving batch after batch hands the slopes' memory back.
    let mut spare = crate::solve(batch.clone()).into_spare();
    let solve_again = |spare: &mut Vec<f64>| {
        let b = batch.clone();
        let t = Instant::now();
        let c = crate::solve::solve_reusing(b, std::mem::take(spare));
        (c, t.elapsed())
    };
    let solve = median(o.runs, || {
        let (c, d) = solve_again(&mut spare);
        spare = c.into_spare();
        Ok(d)
    })?;
    let curves = crate::solve(batch.clone());
    let offsets = sample_offsets(&curves, o.samples)?;
    let total = offsets[curves.len()];
    let floats = total * o.dim;
    crate::samples::ensure_fits("the benchmark's output", floats as u128 * 4)?;
    let mut out = vec![0f32; floats];
    store_loop(&mut out); // touch every page once, outside the timings
    let ceiling = median(o.runs, || Ok(time(|| store_loop(&mut out))))?;
    let rate = |d: Duration| total as f64 / d.as_secs_f64();
    let base = |backend: &'static str, device: String| Figures {
        backend,
        device,
        splines: o.splines,
        points: o.points,
        samples_per_segment: o.samples,
        dim: o.dim,
        samples: total,
        output_bytes: floats * 4,
        solve_s: solve.as_secs_f64(),
        solve_knots_per_s: knots as f64 / solve.as_secs_f64(),
        solve_fresh_memory_s: fresh.as_secs_f64(),
        solve_fresh_memory_knots_per_s: knots as f64 / fresh.as_secs_f64(),
        cpu_store_ceiling_samples_per_s: rate(ceiling),
        gpu_store_ceiling_samples_per_s: None,
        upload_s: None,
        pack_s: None,
        wait_s: None,
        kernel_s: 0.0,
        kernel_samples_per_s: 0.0,
        readback_s: None,
        end_to_end_s: 0.0,
        end_to_end_samples_per_s: 0.0,
        end_to_end_gb_per_s: 0.0,
        kernel_fraction_of_ceiling: 0.0,
        end_to_end_fraction_of_ceiling: 0.0,
        fresh_memory_samples_per_s: None,
        chunks: 1,
        chunk_bytes: None,
    };
    let mut results = Vec::new();
    if o.backend != Which::Gpu {
        let [ceiling, kernel] = medians(o.runs, |i| {
            Ok(match i {
                0 => time(|| store_loop(&mut out)),
                _ => time(|| {
                    crate::cpu::evaluate_into(&curves, o.samples, 0, &offsets, &mut out, None)
                }),
            })
        })?;
        let fresh = median(o.runs, || {
            let t = Instant::now();
            let s = crate::cpu::evaluate(&curves, o.samples, false)?;
            let d = t.elapsed();
            drop(s);
            Ok(d)
        })?;
        let e2e = median(o.runs, || {
            let (c, solved) = solve_again(&mut spare);
            let t = Instant::now();
            crate::cpu::evaluate_into(&c, o.samples, 0, &offsets, &mut out, None);
            let d = solved + t.elapsed();
            spare = c.into_spare();
            Ok(d)
        })?;
        let mut f = base("cpu", format!("{} threads", rayon::current_num_threads()));
        f.cpu_store_ceiling_samples_per_s = rate(ceiling);
        f.kernel_s = kernel.as_secs_f64();
        f.kernel_samples_per_s = rate(kernel);
        f.end_to_end_s = e2e.as_secs_f64();
        f.end_to_end_samples_per_s = rate(e2e);
        f.kernel_fraction_of_ceiling = ceiling.as_secs_f64() / kernel.as_secs_f64();
        f.end_to_end_fraction_of_ceiling = ceiling.as_secs_f64() / e2e.as_secs_f64();
        f.fresh_memory_samples_per_s = Some(rate(fresh));
        results.push(f);
    }
    if o.backend != Which::Cpu {
        let gpu = gpu(o)?;
        // Warm up: pipelines and buffers are made on first use.
        gpu.time_kernel(&curves, o.samples, false, Kernel::StoreOnly)?;
        gpu.time_kernel(&curves, o.samples, false, Kernel::Eval)?;
        let mut phases = Vec::new();
        let [store, kernel, e2e] = medians(o.runs, |i| {
            if i < 2 {
                let kernel = [Kernel::StoreOnly, Kernel::Eval][i];
                return gpu.time_kernel(&curves, o.samples, false, kernel);
            }
            let (c, solved) = solve_again(&mut spare);
            let t = Instant::now();
            let dim = o.dim;
            let timings = gpu.evaluate_chunks(&c, o.samples, false, Kernel::Eval, |chunk| {
                crate::samples::parallel_copy(
                    &mut out[chunk.samples.start * dim..chunk.samples.end * dim],
                    chunk.points,
                );
                Ok(())
            })?;
            let d = solved + t.elapsed();
            spare = c.into_spare();
            phases.push((d, timings));
            Ok(d)
        })?;
        phases.sort_by_key(|p| p.0);
        let timings = phases[phases.len() / 2].1;
        let mut f = base("gpu", gpu.describe());
        f.gpu_store_ceiling_samples_per_s = Some(rate(store));
        f.upload_s = Some((timings.pack + timings.upload).as_secs_f64());
        f.pack_s = Some(timings.pack.as_secs_f64());
        f.wait_s = Some(timings.wait.as_secs_f64());
        f.kernel_s = kernel.as_secs_f64();
        f.kernel_samples_per_s = rate(kernel);
        f.readback_s = Some(timings.readback.as_secs_f64());
        f.end_to_end_s = e2e.as_secs_f64();
        f.end_to_end_samples_per_s = rate(e2e);
        f.kernel_fraction_of_ceiling = store.as_secs_f64() / kernel.as_secs_f64();
        f.end_to_end_fraction_of_ceiling = store.as_secs_f64() / e2e.as_secs_f64();
        f.chunks = timings.chunks;
        f.chunk_bytes = Some(timings.chunk_bytes);
        results.push(f);
    }
    for f in &mut results {
        f.end_to_end_gb_per_s = f.output_bytes as f64 / f.end_to_end_s / 1e9;
    }
    for f in &results {
        if o.json {
            println!("{}", serde_json::to_string(f).expect("figures serialise"));
        } else {
            print_table(f);
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn print_table(f: &Figures) {
    let ms = |s: f64| format!("{:9.2} ms", s * 1e3);
    let m = |r: f64| format!("{:8.0} M samples/s", r / 1e6);
    println!("== {} on {} ==", f.backend, f.device);
    println!(
        "batch: {} splines x {} points, {} samples per segment, dim {}: {} samples, {:.1} MB out, {} chunk(s)",
        f.splines,
        f.points,
        f.samples_per_segment,
        f.dim,
        f.samples,
        f.output_bytes as f64 / 1e6,
        f.chunks
    );
    if let Some(bytes) = f.chunk_bytes {
        println!(
            "chunks of up to {:.1} MB (--chunk-mib to change)",
            bytes as f64 / 1e6
        );
    }
    println!(
        "solve            {}  {:8.0} M knots/s  (reusing memory; into fresh memory {:.2} ms, {:.0} M knots/s)",
        ms(f.solve_s),
        f.solve_knots_per_s / 1e6,
        f.solve_fresh_memory_s * 1e3,
        f.solve_fresh_memory_knots_per_s / 1e6
    );
    println!(
        "cpu store loop   {}  (memory-write ceiling, touched memory)",
        m(f.cpu_store_ceiling_samples_per_s)
    );
    if let Some(g) = f.gpu_store_ceiling_samples_per_s {
        println!(
            "store-only kernel{}  (GPU ceiling, same output and dispatch)",
            m(g)
        );
    }
    if let (Some(u), Some(p)) = (f.upload_s, f.pack_s) {
        println!("pack + upload    {}  (packing {:.2} ms)", ms(u), p * 1e3);
    }
    println!(
        "{}       {}  {}  {:5.1}% of ceiling",
        if f.upload_s.is_some() {
            "kernel    "
        } else {
            "evaluate  "
        },
        ms(f.kernel_s),
        m(f.kernel_samples_per_s),
        100.0 * f.kernel_fraction_of_ceiling
    );
    if let Some(r) = f.fresh_memory_samples_per_s {
        println!("evaluate (fresh memory, page faults included)    {}", m(r));
    }
    if let (Some(r), Some(w)) = (f.readback_s, f.wait_s) {
        println!(
            "readback         {}  (and {:.2} ms waiting for the device)",
            ms(r),
            w * 1e3
        );
    }
    println!(
        "end to end       {}  {}  {:5.2} GB/s  {:5.1}% of ceiling  (solve + evaluate into the caller's memory)",
        ms(f.end_to_end_s),
        m(f.end_to_end_samples_per_s),
        f.end_to_end_gb_per_s,
        100.0 * f.end_to_end_fraction_of_ceiling
    );
}

/// Peak resident memory of this process so far (`VmHWM`), in bytes, where Linux reports it.
fn peak_memory() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    Some(line.split_whitespace().nth(1)?.parse::<u64>().ok()? * 1024)
}

fn sweep(o: &Options) -> Result<ExitCode> {
    let per_spline = (o.points - 1) * o.samples as usize + 1;
    let gpu = if o.backend == Which::Cpu {
        None
    } else {
        Some(gpu(o)?)
    };
    let chunk_samples = 1 << 24;
    let mut buffer = Vec::new();
    if !o.json {
        println!("total samples  backend  seconds  M samples/s  ns/sample  peak memory MB");
    }
    for exp in 5..=9 {
        let splines = (10usize.pow(exp) / per_spline).max(1);
        let curves = crate::solve(crate::random::uniform(o.dim, splines, o.points, exp.into()));
        let offsets = sample_offsets(&curves, o.samples)?;
        let total = offsets[curves.len()];
        let mut rows = Vec::new();
        if o.backend != Which::Gpu {
            let mut consume = |c: crate::gpu::ChunkOut<'_>| {
                std::hint::black_box(c.points);
                Ok(())
            };
            crate::cpu::evaluate_chunks(&curves, o.samples, false, chunk_samples, &mut consume)?;
            let d = median(o.runs, || {
                let t = Instant::now();
                crate::cpu::evaluate_chunks(
                    &curves,
                    o.samples,
                    false,
                    chunk_samples,
                    &mut consume,
                )?;
                Ok(t.elapsed())
            })?;
            rows.push(("cpu", d));
        }
        if let Some(gpu) = &gpu {
            let mut stream = |c: crate::gpu::ChunkOut<'_>| {
                let n = c.points.len();
                buffer.resize(buffer.len().max(n), 0.0);
                buffer[..n].copy_from_slice(c.points);
                Ok(())
            };
            gpu.evaluate_chunks(&curves, o.samples, false, Kernel::Eval, &mut stream)?;
            let d = median(o.runs, || {
                let t = Instant::now();
                gpu.evaluate_chunks(&curves, o.samples, false, Kernel::Eval, &mut stream)?;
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
