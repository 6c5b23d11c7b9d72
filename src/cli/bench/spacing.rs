//! `hermite bench --spacing D`.

use std::process::ExitCode;
use std::time::{Duration, Instant};

use hermite::{Curves, Derivatives, Extrapolate, Layout, Result, Sampling};

use crate::cli::random;
use hermite::testing::report::{Adapter, Host, VERSION};

use super::measure::{gpu, medians, store_loop, stream_into};
use super::options::{Backends, Options};

/// `hermite bench --spacing D`: per backend, the placement (on the CPU in f64, for both:
/// the device evaluates at the parameters the CPU found), and the whole (solve + place +
/// evaluate into touched memory), interleaved with the store ceiling of the same output
/// and with the same backend's whole at `--samples` per segment.
pub(super) fn spacing(o: &Options, d: f64) -> Result<ExitCode> {
    hermite::testing::spacing::validate(d)?;
    let batch = random::uniform(o.dim, o.splines, o.points, 1);
    let curves = hermite::solve(batch.clone());
    let place = |c: &Curves| -> Result<Sampling> {
        Ok(Sampling::at(
            hermite::testing::spacing::parameters(c, d)?,
            Extrapolate::Clamp,
        ))
    };
    let sampling = place(&curves)?;
    let layout = Layout::new(&curves, &sampling, Derivatives::None)?;
    let segments = curves.total_segments();
    let mut out = vec![0f32; layout.floats()];
    store_loop(&mut out);
    let gpu = if o.backend == Backends::Cpu {
        None
    } else {
        Some(gpu(o)?)
    };
    let uniform_sampling = Sampling::per_segment(o.samples);
    let uniform_layout = Layout::new(&curves, &uniform_sampling, Derivatives::None)?;
    let mut uniform_out = vec![0f32; uniform_layout.floats()];
    // One untimed GPU run of each, so that the timed runs write into memory already there.
    let (mut gpu_out, mut gpu_uniform_out) = (Vec::new(), Vec::new());
    if let Some(g) = &gpu {
        stream_into(&mut gpu_out, g, &curves, &sampling)?;
        stream_into(&mut gpu_uniform_out, g, &curves, &uniform_sampling)?;
    }
    // Each backend's whole: solve, place (at --spacing), evaluate into touched memory.
    let cpu_whole = |spaced: bool, out: &mut Vec<f32>| -> Result<()> {
        let c = hermite::solve(batch.clone());
        let sampling = if spaced {
            place(&c)?
        } else {
            uniform_sampling.clone()
        };
        let l = Layout::new(&c, &sampling, Derivatives::None)?;
        hermite::cpu::evaluate_into(&c, &l, out, None, None)
    };
    let gpu_whole = |spaced: bool, out: &mut Vec<f32>| -> Result<()> {
        let Some(g) = &gpu else { return Ok(()) };
        let c = hermite::solve(batch.clone());
        let sampling = if spaced {
            place(&c)?
        } else {
            uniform_sampling.clone()
        };
        stream_into(out, g, &c, &sampling)
    };
    // 0: store ceiling, 1: placement, 2: CPU whole, 3: GPU whole, 4 and 5: the same at
    // --samples.
    let [ceiling, placement, cpu, gpu_d, cpu_uniform, gpu_uniform] = medians(o.runs, |i| {
        let t0 = Instant::now();
        match i {
            0 => store_loop(&mut out),
            1 => drop(place(&curves)?),
            2 => cpu_whole(true, &mut out)?,
            3 => gpu_whole(true, &mut gpu_out)?,
            4 => cpu_whole(false, &mut uniform_out)?,
            _ => gpu_whole(false, &mut gpu_uniform_out)?,
        }
        Ok(t0.elapsed())
    })?;
    let mut rows = vec![("cpu", cpu, cpu_uniform)];
    if gpu.is_some() {
        rows.push(("gpu", gpu_d, gpu_uniform));
    }
    let samples = layout.len();
    let ceiling_rate = samples as f64 / ceiling.as_secs_f64();
    let rate = |d: Duration| samples as f64 / d.as_secs_f64();
    let uniform_samples = uniform_layout.len() as f64;
    let per_spline = samples as f64 / curves.len() as f64;
    for (backend, whole, uniform_d) in rows {
        let uniform_rate = uniform_samples / uniform_d.as_secs_f64();
        let (device, adapter) = match (backend, &gpu) {
            ("gpu", Some(g)) => (g.describe(), Some(Adapter::of(g.info()))),
            _ => (format!("{} threads", rayon::current_num_threads()), None),
        };
        let f = serde_json::json!({
            "backend": backend, "device": device, "spacing": d,
            "hermite_version": VERSION, "host": Host::here(), "adapter": adapter,
            "splines": o.splines, "points": o.points, "dim": o.dim,
            "samples": samples, "samples_per_spline": per_spline,
            "samples_per_segment": (samples - curves.len()) as f64 / segments as f64,
            // On the CPU for both backends: lengths, then the parameter of each sample.
            "place_s": placement.as_secs_f64(),
            "end_to_end_s": whole.as_secs_f64(), "end_to_end_samples_per_s": rate(whole),
            "cpu_store_ceiling_samples_per_s": ceiling_rate,
            "end_to_end_fraction_of_ceiling": rate(whole) / ceiling_rate,
            "uniform_samples_per_segment": o.samples,
            "uniform_end_to_end_samples_per_s": uniform_rate,
            "fraction_of_uniform": rate(whole) / uniform_rate,
        });
        if o.json {
            println!("{f}");
        } else {
            println!(
                "{backend:>4} on {device}: D = {d:e}, {per_spline:.1} samples per spline, placement on the CPU {:.1} ms, \
                 end to end (solve + place + evaluate) {:.1} ms, {:.1} M samples/s, {:.1} % of the store ceiling, \
                 {:.1} % of --samples {} on the same backend ({:.0} M samples/s)",
                placement.as_secs_f64() * 1e3,
                whole.as_secs_f64() * 1e3,
                rate(whole) / 1e6,
                100.0 * rate(whole) / ceiling_rate,
                100.0 * rate(whole) / uniform_rate,
                o.samples,
                uniform_rate / 1e6,
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}
