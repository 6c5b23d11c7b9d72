//! `hermite check`: the GPU against the f64 CPU reference on random batches covering every
//! end condition × knot spacing × dimension, as prose or as one JSON object per adapter.

use std::collections::BTreeMap;
use std::process::ExitCode;
use std::time::Instant;

use serde::Serialize;

use hermite::check::{Comparison, F32_TOLERANCE};
use hermite::gpu::{Gpu, GpuOptions};
use hermite::{Curves, Derivatives, Error, Result, Sampling};
use hermite::{Extrapolate, Parameters};

use super::random::{self, ENDS, KNOTS};
use super::report::{Adapter, Host, VERSION};

/// Options of `hermite check`.
#[derive(Debug, Clone, clap::Args)]
pub struct Options {
    /// Splines in the batch (split over dimensions 1 to 4).
    #[arg(long, default_value_t = 10_000)]
    pub splines: usize,
    /// Seed of the random batch.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Samples per segment.
    #[arg(long, default_value_t = 16)]
    pub samples: u32,
    /// Also sample every batch within this tolerance and verify, in f64 on the CPU, that
    /// every polyline stays within it of its curve.
    #[arg(long, value_name = "T", allow_negative_numbers = true)]
    pub tolerance: Option<f64>,
    /// One JSON object per adapter on standard output instead of prose.
    #[arg(long)]
    pub json: bool,
    /// Check every adapter found (WGPU_BACKEND and WGPU_ADAPTER_NAME still narrow the
    /// search), not only the chosen one; fail if any fails.
    #[arg(long)]
    pub all_adapters: bool,
}

/// How far some samples are from the reference.
#[derive(Debug, Clone, Default, Serialize)]
struct Errors {
    samples: usize,
    max_abs_error: f64,
    /// Relative to each sample's segment scale; compared with `tolerance`.
    max_relative_error: f64,
    worst_spline: usize,
    /// Samples with any value outside the tolerance.
    outside: usize,
}

impl From<&Comparison> for Errors {
    fn from(c: &Comparison) -> Self {
        Errors {
            samples: c.samples,
            max_abs_error: c.max_abs,
            max_relative_error: c.max_rel,
            worst_spline: c.worst_spline,
            outside: c.failures,
        }
    }
}

/// The splines of one end condition × knot spacing × dimension.
#[derive(Debug, Serialize)]
struct Group {
    end: &'static str,
    knots: &'static str,
    dim: usize,
    splines: usize,
    #[serde(flatten)]
    errors: Errors,
}

/// The samples of one way of sampling.
#[derive(Debug, Serialize)]
struct BySampling {
    /// `per_segment`, `at_parameters`, `slope_rules` (per-end pairs, pchip, akima, makima;
    /// per segment) or `tolerance`.
    sampling: &'static str,
    #[serde(flatten)]
    errors: Errors,
}

/// The polylines of `--tolerance T` against their curves.
#[derive(Debug, Serialize)]
struct Polyline {
    tolerance: f64,
    largest_distance: f64,
    worst_spline: usize,
    samples: usize,
    points_per_segment: f64,
    within: bool,
}

/// `hermite check --json`: one adapter's check.
#[derive(Debug, Serialize)]
struct Report {
    hermite_version: &'static str,
    host: Host,
    adapter: Adapter,
    /// What `hermite` made of the device: kernel shape and memory path.
    device: String,
    splines: usize,
    seed: u64,
    samples_per_segment: u32,
    /// The largest accepted relative error of an f32 sample.
    tolerance: f64,
    #[serde(flatten)]
    errors: Errors,
    polyline: Option<Polyline>,
    passed: bool,
    /// Why the check could not run on this adapter, if it could not.
    #[serde(skip_serializing_if = "Option::is_none")]
    error: Option<String>,
    seconds: f64,
    sampling: Vec<BySampling>,
    breakdown: Vec<Group>,
}

impl Report {
    fn new(info: &wgpu::AdapterInfo, o: &Options) -> Self {
        Report {
            hermite_version: VERSION,
            host: Host::here(),
            adapter: Adapter::of(info),
            device: String::new(),
            splines: o.splines,
            seed: o.seed,
            samples_per_segment: o.samples,
            tolerance: F32_TOLERANCE,
            errors: Errors::default(),
            polyline: None,
            passed: false,
            error: None,
            seconds: 0.0,
            sampling: Vec::new(),
            breakdown: Vec::new(),
        }
    }
}

/// Per end condition × knot spacing × dim: how many splines, and their errors.
type Groups = BTreeMap<(&'static str, &'static str, usize), (usize, Comparison)>;

/// The end condition and knot spacing of spline `s` of a `mixed` batch.
fn mixed(s: usize) -> (&'static str, &'static str) {
    let (end, knots) = random::mixed_kind(s);
    (ENDS[end], KNOTS[knots])
}

/// Folds per-spline comparisons of a batch of dim `dim` whose spline `s` is of `kind(s)`
/// into `groups`, and returns their total (spline indices offset by `offset`).
fn fold(
    groups: &mut Groups,
    each: &[Comparison],
    kind: fn(usize) -> (&'static str, &'static str),
    dim: usize,
    offset: usize,
    count: bool,
) -> Comparison {
    let mut total = Comparison::default();
    for (s, c) in each.iter().enumerate() {
        let (end, knots) = kind(s);
        let (splines, g) = groups.entry((end, knots, dim)).or_default();
        *splines += usize::from(count);
        g.merge(c, offset);
        total.merge(c, offset);
    }
    total
}

/// Runs the check on `gpu`, printing prose as it goes unless `quiet`.
fn run_on(gpu: &Gpu, o: &Options, report: &mut Report, quiet: bool) -> Result<()> {
    // Each dim's splines go through three passes (per segment, at parameters, the slope
    // rules), four with a tolerance: the bar counts splines through passes.
    let passes = if o.tolerance.is_some() { 4 } else { 3 };
    let progress = super::progress::bar((o.splines * passes) as u64, "spline checks", true);
    let say = |line: String| {
        if !quiet {
            progress.suspend(|| println!("{line}"));
        }
    };
    report.device = gpu.describe();
    say(format!("adapter: {}", gpu.describe()));
    let sampling = Sampling::per_segment(o.samples);
    let mut groups = Groups::new();
    let mut modes: [Comparison; 4] = Default::default();
    let mut total = Comparison::default();
    let mut within = true;
    let mut polyline = o.tolerance.map(|t| Polyline {
        tolerance: t,
        largest_distance: 0.0,
        worst_spline: 0,
        samples: 0,
        points_per_segment: 0.0,
        within: true,
    });
    let mut segments = 0;
    let mut offset = 0;
    for dim in 1..=4 {
        let count = o.splines / 4 + usize::from(dim <= o.splines % 4);
        let seed = o.seed.wrapping_add(dim as u64);
        let curves = hermite::solve(random::mixed(dim, count, seed));
        let at = random_parameters(&curves, o.seed.wrapping_add(10 + dim as u64))?;
        for (mode, (what, sampling)) in [("per segment", &sampling), ("at parameters", &at)]
            .into_iter()
            .enumerate()
        {
            progress.set_message(format!("dim {dim} {what}"));
            let got = gpu.evaluate(&curves, sampling, Derivatives::Second)?;
            let each = hermite::check::compare_each(&curves, &got)?;
            let c = fold(&mut groups, &each, mixed, dim, offset, mode == 0);
            say(format!(
                "dim {dim}, {what}: {} samples, max abs error {:.3e}, max relative error {:.3e}, {} outside tolerance",
                c.samples, c.max_abs, c.max_rel, c.failures
            ));
            modes[mode].merge(&c, 0);
            total.merge(&c, 0);
            progress.inc(count as u64);
        }
        // The other slope rules (per-end pairs, pchip, akima, makima), per segment.
        progress.set_message(format!("dim {dim} slope rules"));
        let rules = hermite::solve(random::rules(
            dim,
            count,
            o.seed.wrapping_add(30 + dim as u64),
        ));
        let got = gpu.evaluate(&rules, &sampling, Derivatives::Second)?;
        let each = hermite::check::compare_each(&rules, &got)?;
        let c = fold(&mut groups, &each, random::rules_kind, dim, offset, true);
        say(format!(
            "dim {dim}, slope rules: {} samples, max abs error {:.3e}, max relative error {:.3e}, {} outside tolerance",
            c.samples, c.max_abs, c.max_rel, c.failures
        ));
        modes[2].merge(&c, 0);
        total.merge(&c, 0);
        progress.inc(count as u64);
        if let (Some(t), Some(p)) = (o.tolerance, &mut polyline) {
            // Splines of magnitude 1, so that one absolute tolerance suits them all.
            progress.set_message(format!("dim {dim} tolerance"));
            let seed = o.seed.wrapping_add(20 + dim as u64);
            let curves = hermite::solve(random::mixed_unit(dim, count, seed));
            let started = Instant::now();
            let got = gpu.evaluate(&curves, &Sampling::Tolerance(t), Derivatives::First)?;
            let each = hermite::check::compare_each(&curves, &got)?;
            let c = fold(&mut groups, &each, mixed, dim, offset, false);
            let (far, worst) = hermite::check::polyline_distance(&curves, &got.layout)?;
            say(format!(
                "dim {dim}, tolerance {t:e}: {} samples ({:.2} per segment), largest distance {far:.3e} (spline {}), max relative error {:.3e}, {} outside tolerance, {:.2} s",
                c.samples,
                (c.samples - curves.len()) as f64 / curves.total_segments().max(1) as f64,
                worst + offset,
                c.max_rel,
                c.failures,
                started.elapsed().as_secs_f64()
            ));
            if far > p.largest_distance || p.samples == 0 {
                p.largest_distance = far;
                p.worst_spline = worst + offset;
            }
            p.samples += c.samples;
            p.points_per_segment += (c.samples - curves.len()) as f64;
            segments += curves.total_segments();
            within &= far <= t;
            modes[3].merge(&c, 0);
            total.merge(&c, 0);
            progress.inc(count as u64);
        }
        offset += count;
    }
    progress.finish_and_clear();
    if let Some(p) = &mut polyline {
        p.points_per_segment /= segments.max(1) as f64;
        p.within = within;
    }
    report.errors = Errors::from(&total);
    report.polyline = polyline;
    report.passed = total.passed() && within;
    report.sampling = ["per_segment", "at_parameters", "slope_rules", "tolerance"]
        .into_iter()
        .zip(&modes)
        .take(if o.tolerance.is_some() { 4 } else { 3 })
        .map(|(sampling, c)| BySampling {
            sampling,
            errors: Errors::from(c),
        })
        .collect();
    report.breakdown = groups
        .iter()
        .map(|(&(end, knots, dim), (splines, c))| Group {
            end,
            knots,
            dim,
            splines: *splines,
            errors: Errors::from(c),
        })
        .collect();
    say(format!(
        "total: {} samples, max abs error {:.3e}, max relative error {:.3e} (tolerance {F32_TOLERANCE:.0e}), worst spline {}",
        total.samples, total.max_abs, total.max_rel, total.worst_spline
    ));
    let failing: Vec<String> = report
        .breakdown
        .iter()
        .filter(|g| g.errors.outside > 0)
        .map(|g| {
            format!(
                "{} {} dim {} ({} outside)",
                g.end, g.knots, g.dim, g.errors.outside
            )
        })
        .collect();
    say(if failing.is_empty() {
        format!(
            "every one of {} end condition x knot spacing x dim groups within tolerance",
            report.breakdown.len()
        )
    } else {
        format!("groups outside tolerance: {}", failing.join(", "))
    });
    Ok(())
}

/// `hermite check`: exit 0 when every adapter checked passes, 1 when one fails, 2 when one
/// could not be checked (its object says why).
pub fn check(o: &Options) -> Result<ExitCode> {
    if let Some(t) = o.tolerance {
        hermite::tolerance::validate(t)?;
    }
    let options = GpuOptions::from_env()?;
    let gpus = if o.all_adapters {
        let each = Gpu::open_each(&options);
        if each.is_empty() {
            return Err(Gpu::with_options(&options)
                .err()
                .unwrap_or_else(|| Error::gpu("no adapter found")));
        }
        each
    } else {
        let gpu = Gpu::with_options(&options)?;
        vec![(gpu.info().clone(), Ok(gpu))]
    };
    let (mut failed, mut broken) = (false, false);
    for (info, gpu) in gpus {
        let started = Instant::now();
        let mut report = Report::new(&info, o);
        let result = gpu.and_then(|gpu| run_on(&gpu, o, &mut report, o.json));
        report.seconds = started.elapsed().as_secs_f64();
        if let Err(e) = result {
            if !o.all_adapters {
                return Err(e);
            }
            report.passed = false;
            report.error = Some(e.to_string());
            broken = true;
        }
        failed |= !report.passed;
        if o.json {
            println!(
                "{}",
                serde_json::to_string(&report).expect("report serialises")
            );
        } else if let Some(e) = &report.error {
            println!("{}: check could not run: {e}", info.name);
        } else {
            println!("time: {:.2} s", report.seconds);
            if report.passed {
                println!("check passed");
            } else {
                println!(
                    "check FAILED: {} samples outside tolerance{}",
                    report.errors.outside,
                    if report.polyline.as_ref().is_none_or(|p| p.within) {
                        ""
                    } else {
                        ", a polyline farther from its curve than the tolerance"
                    }
                );
            }
        }
    }
    Ok(ExitCode::from(if broken {
        2
    } else if failed {
        1
    } else {
        0
    }))
}

/// Eight random parameters per spline, from a fifth of its knot span before its first knot
/// to a fifth after its last, extrapolated by extending the end cubics.
fn random_parameters(curves: &Curves, seed: u64) -> Result<Sampling> {
    let mut rng = random::Rng::new(seed);
    let lists: Vec<Vec<f64>> = (0..curves.len())
        .map(|s| {
            let x = curves.knots(s);
            let (a, b) = (x[0], x[x.len() - 1]);
            let margin = 0.2 * (b - a);
            (0..8)
                .map(|_| rng.uniform(a - margin, b + margin))
                .collect()
        })
        .collect();
    Ok(Sampling::at(
        Parameters::from_lists(&lists)?,
        Extrapolate::Extend,
    ))
}
