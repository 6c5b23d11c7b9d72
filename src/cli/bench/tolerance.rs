//! `hermite bench --tolerance T`.

use std::process::ExitCode;
use std::time::{Duration, Instant};

use hermite::{Derivatives, Layout, Result, Sampling};

use crate::cli::random;
use hermite::testing::report::{Adapter, Host, VERSION};

use super::measure::{gpu, medians, store_loop, stream_into};
use super::options::{Backends, Options};

/// `hermite bench --tolerance T`: per backend, the placement, the evaluation of the placed
/// samples and the whole (solve + place + evaluate: on the CPU as `eval` does, the
/// positions the placement formed in memory of their own; on the device into touched
/// memory), interleaved with
/// the store ceiling of the same output and with the same backend's whole at `--samples`
/// per segment (the rate a tolerance's is held to), and the points per segment against
/// the uniform bound `ceil(sqrt(max |c''| / 8T))`.
pub(super) fn tolerance(o: &Options, t: f64) -> Result<ExitCode> {
    hermite::tolerance::validate(t)?;
    let batch = random::uniform(o.dim, o.splines, o.points, 1);
    let curves = hermite::solve(batch.clone());
    let sampling = Sampling::Tolerance(t);
    let layout = Layout::new(&curves, &sampling, Derivatives::None)?;
    let segments = curves.total_segments();
    let uniform: usize = hermite::with_dim!(o.dim, D => (0..curves.len())
        .map(|s| (0..curves.segments(s)).map(|k| {
            let l = hermite::tolerance::Local::<D>::of(&curves, s, k);
            let norm = |v: [f64; D]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
            let most = norm(l.d2(0.0)).max(norm(l.d2(1.0)));
            ((most / (8.0 * t)).sqrt().ceil() as usize).max(1)
        }).sum::<usize>())
        .sum());
    let mut out = vec![0f32; layout.floats()];
    store_loop(&mut out);
    let gpu = if o.backend == Backends::Cpu {
        None
    } else {
        Some(gpu(o)?)
    };
    let dim = o.dim;
    let uniform_sampling = Sampling::per_segment(o.samples);
    let uniform_layout = Layout::new(&curves, &uniform_sampling, Derivatives::None)?;
    let mut uniform_out = vec![0f32; uniform_layout.floats()];
    // The GPU places its own samples (in f32: a few more or fewer than the CPU's).
    // One untimed GPU run of each, as the CPU's layout and touched output above: its sample
    // count, and its output memory allocated before the timed runs write into it.
    let (mut gpu_out, mut gpu_uniform_out) = (Vec::new(), Vec::new());
    let gpu_samples = match &gpu {
        Some(g) => {
            stream_into(&mut gpu_out, g, &curves, &sampling)?;
            stream_into(&mut gpu_uniform_out, g, &curves, &uniform_sampling)?;
            gpu_out.len() / dim
        }
        None => 0,
    };
    // Each backend's whole: solve, sample, evaluate into touched memory; on the CPU within
    // a tolerance as `eval` samples, the positions the placement formed as it walked, in
    // memory of their own.
    let cpu_whole = |sampling: &Sampling, out: &mut Vec<f32>| -> Result<()> {
        let c = hermite::solve(batch.clone());
        if let Sampling::Tolerance(_) = sampling {
            std::hint::black_box(hermite::cpu::evaluate(&c, sampling, Derivatives::None)?);
            return Ok(());
        }
        let l = Layout::new(&c, sampling, Derivatives::None)?;
        hermite::cpu::evaluate_into(&c, &l, out, None, None)
    };
    let gpu_whole = |sampling: &Sampling, out: &mut Vec<f32>| -> Result<()> {
        match &gpu {
            Some(g) => stream_into(out, g, &hermite::solve(batch.clone()), sampling),
            None => Ok(()),
        }
    };
    // 0: store ceiling, 1: placement, 2: CPU whole, 3: GPU whole, 4 and 5: the same at
    // --samples.
    let [ceiling, place, cpu, gpu_whole, cpu_uniform, gpu_uniform] = medians(o.runs, |i| {
        let t0 = Instant::now();
        match i {
            0 => store_loop(&mut out),
            1 => drop(Layout::new(&curves, &sampling, Derivatives::None)?),
            2 => cpu_whole(&sampling, &mut out)?,
            3 => gpu_whole(&sampling, &mut gpu_out)?,
            4 => cpu_whole(&uniform_sampling, &mut uniform_out)?,
            _ => gpu_whole(&uniform_sampling, &mut gpu_uniform_out)?,
        }
        Ok(t0.elapsed())
    })?;
    let mut rows = vec![("cpu", cpu, layout.len(), cpu_uniform)];
    if gpu.is_some() {
        rows.push(("gpu", gpu_whole, gpu_samples, gpu_uniform));
    }
    // The store ceiling is per CPU sample; the rates are per backend's own.
    let ceiling_rate = layout.len() as f64 / ceiling.as_secs_f64();
    let uniform_samples = uniform_layout.len() as f64;
    for (backend, d, samples, uniform_d) in rows {
        let rate = |d: Duration| samples as f64 / d.as_secs_f64();
        let uniform_rate = uniform_samples / uniform_d.as_secs_f64();
        let per_segment = (samples - curves.len()) as f64 / segments as f64;
        let fraction = rate(d) / ceiling_rate;
        let device = match (backend, &gpu) {
            ("gpu", Some(g)) => g.describe(),
            _ => format!("{} threads", rayon::current_num_threads()),
        };
        let adapter = match (backend, &gpu) {
            ("gpu", Some(g)) => Some(Adapter::of(g.info())),
            _ => None,
        };
        let f = serde_json::json!({
            "backend": backend, "device": device, "tolerance": t,
            "hermite_version": VERSION, "host": Host::here(), "adapter": adapter,
            "splines": o.splines, "points": o.points, "dim": o.dim,
            "samples": samples, "points_per_segment": per_segment,
            "uniform_bound_points_per_segment": uniform as f64 / segments as f64,
            // The CPU's placement alone; the GPU places on the device, inside its whole.
            "place_s": (backend == "cpu").then_some(place.as_secs_f64()),
            "end_to_end_s": d.as_secs_f64(), "end_to_end_points_per_s": rate(d),
            "cpu_store_ceiling_samples_per_s": ceiling_rate,
            "end_to_end_fraction_of_ceiling": fraction,
            "uniform_samples_per_segment": o.samples,
            "uniform_end_to_end_samples_per_s": uniform_rate,
            "fraction_of_uniform": rate(d) / uniform_rate,
        });
        if o.json {
            println!("{f}");
        } else {
            let placement = if backend == "cpu" {
                format!("placement {:.1} ms, ", place.as_secs_f64() * 1e3)
            } else {
                "placed on the device, ".to_string()
            };
            println!(
                "{backend:>4} on {device}: T = {t:e}, {per_segment:.2} points per segment (uniform bound {:.2}), {placement}\
                 end to end (solve + place + evaluate) {:.1} ms, {:.0} M points/s, {:.1} % of the store ceiling, \
                 {:.1} % of --samples {} on the same backend ({:.0} M samples/s)",
                uniform as f64 / segments as f64,
                d.as_secs_f64() * 1e3,
                rate(d) / 1e6,
                100.0 * fraction,
                100.0 * rate(d) / uniform_rate,
                o.samples,
                uniform_rate / 1e6,
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}
