//! The command's `info --json` and `check --json` objects, as JSON text the Python layer
//! loads: the same keys and, for the same options on the same adapter, the same values
//! (but the time a check took). A test compares them with the command's.

use std::collections::BTreeMap;
use std::time::Instant;

use pyo3::prelude::*;
use serde_json::{Value, json};

use hermite::check::{Comparison, F32_TOLERANCE};
use hermite::gpu::{Found, Gpu, GpuOptions, RANKING};
use hermite::testing::random::{self, ENDS, KNOTS};
use hermite::{Curves, Derivatives, Extrapolate, Parameters, Sampling};

use crate::errors::py_err;

/// The library's version: the command's `hermite_version`.
const VERSION: &str = env!("CARGO_PKG_VERSION");

/// This machine, as the command's reports name it.
fn host() -> Value {
    let info = std::fs::read_to_string("/proc/cpuinfo").unwrap_or_default();
    let field = |key: &str| {
        info.lines()
            .filter_map(|l| l.split_once(':'))
            .find(|(k, _)| k.trim() == key)
            .map(|(_, v)| v.trim().to_string())
    };
    let number = |key: &str| field(key).and_then(|v| v.parse::<u32>().ok());
    json!({
        "cpu": field("model name").or_else(|| field("Hardware")).unwrap_or_else(|| "unknown".into()),
        "cpu_family": number("cpu family"),
        "cpu_model": number("model"),
        "cores": std::thread::available_parallelism().map_or(1, |n| n.get()),
        "os": std::env::consts::OS,
        "arch": std::env::consts::ARCH,
    })
}

/// An adapter as the command's reports name it.
fn adapter(info: &wgpu::AdapterInfo) -> Value {
    let device_type = match info.device_type {
        wgpu::DeviceType::DiscreteGpu => "discrete_gpu",
        wgpu::DeviceType::IntegratedGpu => "integrated_gpu",
        wgpu::DeviceType::VirtualGpu => "virtual_gpu",
        wgpu::DeviceType::Cpu => "cpu",
        wgpu::DeviceType::Other => "other",
    };
    json!({
        "name": info.name,
        "vendor": info.vendor,
        "device": info.device,
        "device_type": device_type,
        "driver": info.driver,
        "driver_info": info.driver_info,
        "backend": info.backend.to_str(),
    })
}

/// `hermite info --json`: every adapter, what it offers, and which one is chosen and why.
#[pyfunction]
pub fn info_json(py: Python<'_>) -> PyResult<String> {
    let options = GpuOptions::from_env().map_err(py_err)?;
    let choice = options.adapter().clone();
    let auto_choice = choice.clone().with_hardware_only(true);
    let found: Vec<Found> = py.detach(|| choice.survey());
    let chosen = found.iter().position(|f| choice.accepts(&f.info));
    let auto = found.iter().position(|f| auto_choice.accepts(&f.info));
    let name = |i: Option<usize>| i.map(|i| found[i].info.name.clone());
    let adapters: Vec<Value> = found
        .iter()
        .enumerate()
        .map(|(i, f)| {
            let why = match (choice.refuses(&f.info), chosen) {
                (Some(r), _) => format!("skipped: {r}"),
                (None, Some(c)) if c == i => {
                    "chosen: the best-ranked adapter the filters accept".to_string()
                }
                (None, _) => format!("skipped: ranked after {}", name(chosen).unwrap_or_default()),
            };
            let why = match auto_choice.refuses(&f.info) {
                Some(r) if chosen == Some(i) => format!("{why}; not for --backend auto: {r}"),
                _ => why,
            };
            let mut a = adapter(&f.info);
            let features: Vec<String> = f
                .features
                .iter_names()
                .map(|(n, _)| n.to_string())
                .collect();
            let extra = json!({
                "index": i,
                "subgroup_min_size": f.info.subgroup_min_size,
                "subgroup_max_size": f.info.subgroup_max_size,
                "timestamps": f.features.contains(wgpu::Features::TIMESTAMP_QUERY),
                "features": features,
                "limits": serde_json::to_value(&f.limits).expect("limits serialise"),
                "chosen": chosen == Some(i),
                "auto": auto == Some(i),
                "why": why,
            });
            if let (Value::Object(a), Value::Object(extra)) = (&mut a, extra) {
                a.extend(extra);
            }
            a
        })
        .collect();
    let why = match (chosen, found.is_empty()) {
        (Some(_), _) => format!(
            "{}: the best-ranked adapter ({RANKING}) the filters accept",
            name(chosen).unwrap_or_default()
        ),
        (None, true) => "no adapter found: install a Vulkan driver (for a software one, \
                         apt-get install mesa-vulkan-drivers)"
            .into(),
        (None, false) => "no adapter matches WGPU_ADAPTER_NAME".into(),
    };
    let auto_why = match auto {
        Some(_) => format!("{}: a hardware GPU", name(auto).unwrap_or_default()),
        None => "no hardware GPU: --backend auto evaluates on the CPU, which is faster than \
                 a software adapter on the same cores"
            .into(),
    };
    let backends: Vec<String> = choice
        .backends
        .iter_names()
        .map(|(n, _)| n.to_lowercase())
        .collect();
    let info = json!({
        "hermite_version": VERSION,
        "host": host(),
        "backends": backends,
        "adapter_name": choice.name,
        "ranking": RANKING,
        "adapters": adapters,
        "chosen": chosen,
        "auto": auto,
        "why": why,
        "auto_why": auto_why,
    });
    Ok(info.to_string())
}

/// A comparison's figures under the command's names.
fn errors(c: &Comparison) -> Value {
    json!({
        "samples": c.samples,
        "max_abs_error": c.max_abs,
        "max_relative_error": c.max_rel,
        "worst_spline": c.worst_spline,
        "outside": c.failures,
    })
}

/// `errors(c)` with `more` added.
fn with_errors(mut more: Value, c: &Comparison) -> Value {
    if let (Value::Object(m), Value::Object(e)) = (&mut more, errors(c)) {
        m.extend(e);
    }
    more
}

/// The end condition and knot spacing of spline `s` of a `mixed` batch.
fn mixed(s: usize) -> (&'static str, &'static str) {
    let (end, knots) = random::mixed_kind(s);
    (ENDS[end], KNOTS[knots])
}

/// Per end condition × knot spacing × dim: how many splines, and their errors.
type Groups = BTreeMap<(&'static str, &'static str, usize), (usize, Comparison)>;

/// Folds per-spline comparisons into `groups` (as the command's `check` does) and returns
/// their total, spline indices offset by `offset`.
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

/// Eight random parameters per spline, from a fifth of its knot span before its first knot
/// to a fifth after its last, extrapolated by extending the end cubics (as the command).
fn random_parameters(curves: &Curves, seed: u64) -> hermite::Result<Sampling> {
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

/// `hermite check --json` on the chosen adapter: the same random batches (from `seed`),
/// passes and figures as the command's.
#[pyfunction]
#[pyo3(signature = (splines, seed, samples, tolerance=None))]
pub fn check_json(
    py: Python<'_>,
    splines: usize,
    seed: u64,
    samples: u32,
    tolerance: Option<f64>,
) -> PyResult<String> {
    if let Some(t) = tolerance {
        hermite::tolerance::validate(t).map_err(py_err)?;
    }
    let options = GpuOptions::from_env().map_err(py_err)?;
    let started = Instant::now();
    let report = py
        .detach(|| {
            let gpu = Gpu::with_options(&options)?;
            run(&gpu, splines, seed, samples, tolerance)
        })
        .map_err(py_err)?;
    let mut report = report;
    report["seconds"] = json!(started.elapsed().as_secs_f64());
    Ok(report.to_string())
}

/// The command's `run_on`, without its prose: every pass of every dim, folded by end
/// condition × knot spacing × dim and by way of sampling.
fn run(
    gpu: &Gpu,
    splines: usize,
    seed: u64,
    samples: u32,
    tolerance: Option<f64>,
) -> hermite::Result<Value> {
    let sampling = Sampling::per_segment(samples);
    let mut groups = Groups::new();
    let mut modes: [Comparison; 4] = Default::default();
    let mut total = Comparison::default();
    let mut within = true;
    // (largest distance, its spline, samples, points per segment)
    let mut polyline = (0.0f64, 0usize, 0usize, 0.0f64);
    let mut segments = 0;
    let mut offset = 0;
    for dim in 1..=4 {
        let count = splines / 4 + usize::from(dim <= splines % 4);
        let curves = hermite::solve(random::mixed(dim, count, seed.wrapping_add(dim as u64)));
        let at = random_parameters(&curves, seed.wrapping_add(10 + dim as u64))?;
        for (mode, sampling) in [&sampling, &at].into_iter().enumerate() {
            let got = gpu.evaluate(&curves, sampling, Derivatives::Second)?;
            let each = hermite::check::compare_each(&curves, &got)?;
            let c = fold(&mut groups, &each, mixed, dim, offset, mode == 0);
            modes[mode].merge(&c, 0);
            total.merge(&c, 0);
        }
        let rules = hermite::solve(random::rules(
            dim,
            count,
            seed.wrapping_add(30 + dim as u64),
        ));
        let got = gpu.evaluate(&rules, &sampling, Derivatives::Second)?;
        let each = hermite::check::compare_each(&rules, &got)?;
        let c = fold(&mut groups, &each, random::rules_kind, dim, offset, true);
        modes[2].merge(&c, 0);
        total.merge(&c, 0);
        if let Some(t) = tolerance {
            let unit = seed.wrapping_add(20 + dim as u64);
            let curves = hermite::solve(random::mixed_unit(dim, count, unit));
            let got = gpu.evaluate(&curves, &Sampling::Tolerance(t), Derivatives::First)?;
            let each = hermite::check::compare_each(&curves, &got)?;
            let c = fold(&mut groups, &each, mixed, dim, offset, false);
            let (far, worst) = hermite::check::polyline_distance(&curves, &got.layout)?;
            if far > polyline.0 || polyline.2 == 0 {
                (polyline.0, polyline.1) = (far, worst + offset);
            }
            polyline.2 += c.samples;
            polyline.3 += (c.samples - curves.len()) as f64;
            segments += curves.total_segments();
            within &= far <= t;
            modes[3].merge(&c, 0);
            total.merge(&c, 0);
        }
        offset += count;
    }
    let polyline = tolerance.map(|t| {
        json!({
            "tolerance": t,
            "largest_distance": polyline.0,
            "worst_spline": polyline.1,
            "samples": polyline.2,
            "points_per_segment": polyline.3 / segments.max(1) as f64,
            "within": within,
        })
    });
    let by_sampling: Vec<Value> = ["per_segment", "at_parameters", "slope_rules", "tolerance"]
        .into_iter()
        .zip(&modes)
        .take(if tolerance.is_some() { 4 } else { 3 })
        .map(|(sampling, c)| with_errors(json!({ "sampling": sampling }), c))
        .collect();
    let breakdown: Vec<Value> = groups
        .iter()
        .map(|(&(end, knots, dim), (splines, c))| {
            with_errors(
                json!({ "end": end, "knots": knots, "dim": dim, "splines": splines }),
                c,
            )
        })
        .collect();
    let report = json!({
        "hermite_version": VERSION,
        "host": host(),
        "adapter": adapter(gpu.info()),
        "device": gpu.describe(),
        "splines": splines,
        "seed": seed,
        "samples_per_segment": samples,
        "tolerance": F32_TOLERANCE,
        "polyline": polyline,
        "passed": total.passed() && within,
        "seconds": 0.0,
        "sampling": by_sampling,
        "breakdown": breakdown,
    });
    Ok(with_errors(report, &total))
}
