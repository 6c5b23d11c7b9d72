//! `hermite check`'s run, which Python's `hermite.check()` runs too: the device against
//! the f64 CPU reference on the random batches of [`super::random`] (every end condition ×
//! knot spacing × dimension, per segment, at random parameters, the slope rules; within a
//! tolerance and D apart along the curves when asked), folded into `check --json`'s object,
//! [`Report`]. The caller chooses the adapters, times the run and shows its progress.

use std::collections::BTreeMap;
use std::time::Instant;

use serde::Serialize;

use super::random::{self, ENDS, KNOTS};
use super::report::{Adapter, Host, VERSION};
use crate::check::{Comparison, F32_TOLERANCE};
use crate::gpu::Gpu;
use crate::{Curves, Derivatives, Error, Extrapolate, Parameters, Result, Sampling};

/// What to check: `splines` random splines from `seed` (split over dimensions 1 to 4),
/// `samples` per segment; with `tolerance`, also sampled within it and every polyline
/// measured against its curve; with `spacing`, also sampled that far apart along the
/// curves and the gaps measured.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    pub splines: usize,
    pub seed: u64,
    pub samples: u32,
    pub tolerance: Option<f64>,
    pub spacing: Option<f64>,
}

impl Plan {
    /// Refuses a tolerance or a spacing that cannot be sampled.
    pub fn validate(&self) -> Result<()> {
        if let Some(t) = self.tolerance {
            crate::tolerance::validate(t)?;
        }
        if let Some(d) = self.spacing {
            super::spacing::validate(d)?;
        }
        Ok(())
    }

    /// Splines times passes: each dim's splines go through three passes (per segment, at
    /// parameters, the slope rules), one more with a tolerance and one with a spacing.
    pub fn work(&self) -> usize {
        let passes =
            3 + usize::from(self.tolerance.is_some()) + usize::from(self.spacing.is_some());
        self.splines * passes
    }
}

/// What a check tells its caller as it goes (the command: a progress bar and prose on
/// standard output; Python: nothing, as `()` does).
pub trait Progress {
    /// A pass begins (`dim 2 per segment`).
    fn pass(&mut self, _what: &str) {}
    /// `splines` more splines went through a pass ([`Plan::work`] in all).
    fn advance(&mut self, _splines: usize) {}
    /// One line of prose: a pass's figures, the totals.
    fn say(&mut self, _line: &str) {}
}

impl Progress for () {}

/// How far some samples are from the reference.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Errors {
    pub samples: usize,
    pub max_abs_error: f64,
    /// Relative to each sample's segment scale; compared with `tolerance`.
    pub max_relative_error: f64,
    pub worst_spline: usize,
    /// Samples with any value outside the tolerance.
    pub outside: usize,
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
pub struct Group {
    pub end: &'static str,
    pub knots: &'static str,
    pub dim: usize,
    pub splines: usize,
    #[serde(flatten)]
    pub errors: Errors,
}

/// The samples of one way of sampling.
#[derive(Debug, Serialize)]
pub struct BySampling {
    /// `per_segment`, `at_parameters`, `slope_rules` (per-end pairs, pchip, akima, makima;
    /// per segment), `tolerance` or `spacing`.
    pub sampling: &'static str,
    #[serde(flatten)]
    pub errors: Errors,
}

/// The polylines of `--tolerance T` against their curves.
#[derive(Debug, Serialize)]
pub struct Polyline {
    pub tolerance: f64,
    pub largest_distance: f64,
    pub worst_spline: usize,
    pub samples: usize,
    pub points_per_segment: f64,
    pub within: bool,
}

/// The samples of `--spacing D` against their curves: the largest departure of a gap
/// from D (the last gap: beyond D), relative to D.
#[derive(Debug, Serialize)]
pub struct Spacing {
    pub spacing: f64,
    pub samples: usize,
    /// At the parameters found on the CPU, along the f64 curve.
    pub cpu_gap_error: f64,
    pub cpu_worst_spline: usize,
    /// Between the device's samples, each where it lies along the curve.
    pub device_gap_error: f64,
    pub device_worst_spline: usize,
    /// The largest last gap of a spline, relative to D (at most 1).
    pub largest_last_gap: f64,
    pub within: bool,
}

/// Accepted departure of a gap from D, relative to D: on the CPU in f64, on the device.
pub const SPACING_F64: f64 = 1e-9;
pub const SPACING_F32: f64 = 1e-5;

/// `hermite check --json`: one adapter's check.
#[derive(Debug, Serialize)]
pub struct Report {
    pub hermite_version: &'static str,
    pub host: Host,
    pub adapter: Adapter,
    /// What `hermite` made of the device: kernel shape and memory path.
    pub device: String,
    pub splines: usize,
    pub seed: u64,
    pub samples_per_segment: u32,
    /// The largest accepted relative error of an f32 sample.
    pub tolerance: f64,
    #[serde(flatten)]
    pub errors: Errors,
    pub polyline: Option<Polyline>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub spacing: Option<Spacing>,
    pub passed: bool,
    /// Why the check could not run on this adapter, if it could not.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    pub seconds: f64,
    pub sampling: Vec<BySampling>,
    pub breakdown: Vec<Group>,
}

impl Report {
    /// The report of `o` on the adapter `info`, before the check runs.
    pub fn new(info: &wgpu::AdapterInfo, o: &Plan) -> Self {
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
            spacing: None,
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

/// Runs the check of `o` on `gpu` into `report`, telling `progress` as it goes.
pub fn run_on(gpu: &Gpu, o: &Plan, report: &mut Report, progress: &mut dyn Progress) -> Result<()> {
    report.device = gpu.describe();
    progress.say(&format!("adapter: {}", gpu.describe()));
    let sampling = Sampling::per_segment(o.samples);
    let mut groups = Groups::new();
    let mut modes: [Comparison; 5] = Default::default();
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
    let mut spacing = o.spacing.map(|d| Spacing {
        spacing: d,
        samples: 0,
        cpu_gap_error: 0.0,
        cpu_worst_spline: 0,
        device_gap_error: 0.0,
        device_worst_spline: 0,
        largest_last_gap: 0.0,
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
            progress.pass(&format!("dim {dim} {what}"));
            let got = gpu.evaluate(&curves, sampling, Derivatives::Second)?;
            let each = hermite::check::compare_each(&curves, &got)?;
            let c = fold(&mut groups, &each, mixed, dim, offset, mode == 0);
            progress.say(&format!(
                "dim {dim}, {what}: {} samples, max abs error {:.3e}, max relative error {:.3e}, {} outside tolerance",
                c.samples, c.max_abs, c.max_rel, c.failures
            ));
            modes[mode].merge(&c, 0);
            total.merge(&c, 0);
            progress.advance(count);
        }
        // The other slope rules (per-end pairs, pchip, akima, makima), per segment.
        progress.pass(&format!("dim {dim} slope rules"));
        let rules = hermite::solve(random::rules(
            dim,
            count,
            o.seed.wrapping_add(30 + dim as u64),
        ));
        let got = gpu.evaluate(&rules, &sampling, Derivatives::Second)?;
        let each = hermite::check::compare_each(&rules, &got)?;
        let c = fold(&mut groups, &each, random::rules_kind, dim, offset, true);
        progress.say(&format!(
            "dim {dim}, slope rules: {} samples, max abs error {:.3e}, max relative error {:.3e}, {} outside tolerance",
            c.samples, c.max_abs, c.max_rel, c.failures
        ));
        modes[2].merge(&c, 0);
        total.merge(&c, 0);
        progress.advance(count);
        if let (Some(t), Some(p)) = (o.tolerance, &mut polyline) {
            // Splines of magnitude 1, so that one absolute tolerance suits them all.
            progress.pass(&format!("dim {dim} tolerance"));
            let seed = o.seed.wrapping_add(20 + dim as u64);
            let curves = hermite::solve(random::mixed_unit(dim, count, seed));
            let started = Instant::now();
            let got = gpu.evaluate(&curves, &Sampling::Tolerance(t), Derivatives::First)?;
            let each = hermite::check::compare_each(&curves, &got)?;
            let c = fold(&mut groups, &each, mixed, dim, offset, false);
            let (far, worst) = hermite::check::polyline_distance(&curves, &got.layout)?;
            progress.say(&format!(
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
            progress.advance(count);
        }
        if let Some(sp) = &mut spacing {
            // Splines of magnitude 1, so that one absolute spacing suits them all.
            let d = sp.spacing;
            progress.pass(&format!("dim {dim} spacing"));
            let seed = o.seed.wrapping_add(40 + dim as u64);
            let curves = hermite::solve(random::mixed_unit(dim, count, seed));
            let started = Instant::now();
            let sampling =
                Sampling::at(super::spacing::parameters(&curves, d)?, Extrapolate::Clamp);
            let got = gpu.evaluate(&curves, &sampling, Derivatives::None)?;
            let each = hermite::check::compare_each(&curves, &got)?;
            let c = fold(&mut groups, &each, mixed, dim, offset, false);
            let gaps = spacing_gaps(&curves, &got, d)?;
            progress.say(&format!(
                "dim {dim}, spacing {d:e}: {} samples, gaps from D within {:.2e} D on the CPU (f64, spline {}), {:.2e} D on the device (spline {}), last gap at most {:.3} D, max relative error {:.3e}, {} outside tolerance, {:.2} s",
                c.samples,
                gaps.cpu.0,
                gaps.cpu.1 + offset,
                gaps.device.0,
                gaps.device.1 + offset,
                gaps.last,
                c.max_rel,
                c.failures,
                started.elapsed().as_secs_f64()
            ));
            if gaps.cpu.0 > sp.cpu_gap_error || sp.samples == 0 {
                (sp.cpu_gap_error, sp.cpu_worst_spline) = (gaps.cpu.0, gaps.cpu.1 + offset);
            }
            if gaps.device.0 > sp.device_gap_error || sp.samples == 0 {
                (sp.device_gap_error, sp.device_worst_spline) =
                    (gaps.device.0, gaps.device.1 + offset);
            }
            sp.largest_last_gap = sp.largest_last_gap.max(gaps.last);
            sp.samples += c.samples;
            sp.within &= gaps.cpu.0 <= SPACING_F64
                && gaps.device.0 <= SPACING_F32
                && gaps.last <= 1.0 + SPACING_F64
                && gaps.empty == 0;
            modes[4].merge(&c, 0);
            total.merge(&c, 0);
            progress.advance(count);
        }
        offset += count;
    }
    if let Some(p) = &mut polyline {
        p.points_per_segment /= segments.max(1) as f64;
        p.within = within;
    }
    report.errors = Errors::from(&total);
    report.polyline = polyline;
    report.passed = total.passed() && within && spacing.as_ref().is_none_or(|s| s.within);
    report.spacing = spacing;
    let taken = [true, true, true, o.tolerance.is_some(), o.spacing.is_some()];
    report.sampling = [
        "per_segment",
        "at_parameters",
        "slope_rules",
        "tolerance",
        "spacing",
    ]
    .into_iter()
    .zip(&modes)
    .zip(taken)
    .filter(|&(_, taken)| taken)
    .map(|((sampling, c), _)| BySampling {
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
    progress.say(&format!(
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
    progress.say(&if failing.is_empty() {
        format!(
            "every one of {} end condition x knot spacing x dim groups within tolerance",
            report.breakdown.len()
        )
    } else {
        format!("groups outside tolerance: {}", failing.join(", "))
    });
    Ok(())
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

/// How far the gaps of `--spacing D` samples are from D, relative to D: the largest and
/// its spline at the parameters (f64) and between the device's samples, the largest last
/// gap, and how many splines of positive length have an empty last gap.
struct Gaps {
    cpu: (f64, usize),
    device: (f64, usize),
    last: f64,
    empty: usize,
}

/// The gaps of `samples`, taken at `--spacing D` parameters, measured along the f64 curve
/// by a quadrature of its own ([`arc`]). A device sample lies along the curve where its
/// displacement from the f64 point, projected on the tangent, moves it.
fn spacing_gaps(curves: &Curves, samples: &hermite::Samples, d: f64) -> Result<Gaps> {
    use rayon::prelude::*;
    let layout = &samples.layout;
    let Sampling::At { parameters, .. } = &layout.sampling else {
        return Err(Error::Invalid(
            "spacing_gaps takes --spacing samples".into(),
        ));
    };
    let reference = hermite::cpu::reference(curves, &layout.sampling, Derivatives::First)?;
    let (dim, derivs) = (
        curves.dim(),
        reference.derivatives.as_deref().expect("first derivatives"),
    );
    let each: Vec<(f64, f64, f64, bool)> = (0..curves.len())
        .into_par_iter()
        .map(|s| {
            let t = parameters.spline(s);
            let base = layout.offsets[s];
            // Where sample i lies along the curve, past where it was placed.
            let shift = |i: usize| {
                let j = (base + i) * dim;
                let (mut along, mut speed) = (0.0, 0.0);
                for c in 0..dim {
                    let v = derivs[j + c];
                    along += (f64::from(samples.points[j + c]) - reference.points[j + c]) * v;
                    speed += v * v;
                }
                if speed > 0.0 {
                    along / speed.sqrt()
                } else {
                    0.0
                }
            };
            let (mut cpu, mut device, mut last) = (0.0_f64, 0.0_f64, 0.0);
            let n = t.len() - 1;
            for i in 0..n {
                let gap = arc(curves, s, t[i], t[i + 1]);
                let moved = gap + shift(i + 1) - shift(i);
                if i + 1 < n {
                    cpu = cpu.max((gap - d).abs() / d);
                    device = device.max((moved - d).abs() / d);
                } else {
                    last = gap / d;
                    cpu = cpu.max(last - 1.0);
                    device = device.max(moved / d - 1.0);
                }
            }
            (cpu, device, last, n > 1 && last <= 0.0)
        })
        .collect();
    let worst = |pick: fn(&(f64, f64, f64, bool)) -> f64| {
        each.iter().enumerate().fold(
            (0.0, 0),
            |(m, w), (s, e)| if pick(e) > m { (pick(e), s) } else { (m, w) },
        )
    };
    Ok(Gaps {
        cpu: worst(|e| e.0),
        device: worst(|e| e.1),
        last: each.iter().fold(0.0, |m, e| m.max(e.2)),
        empty: each.iter().filter(|e| e.3).count(),
    })
}

/// Arc length of spline `s` from parameter `a` to `b`, by a quadrature of its own (not
/// `Curves::length`'s): the 8-point Gauss–Legendre rule on each piece between the knots and
/// the sign changes of a coordinate of p', of the speed from [`Curves::eval`], halved until
/// the halves agree with the whole to 1e-13 of the piece's length.
pub fn arc(curves: &Curves, s: usize, a: f64, b: f64) -> f64 {
    const X: [f64; 4] = [
        0.183_434_642_495_649_8,
        0.525_532_409_916_329,
        0.796_666_477_413_626_7,
        0.960_289_856_497_536_3,
    ];
    const W: [f64; 4] = [
        0.362_683_783_378_362,
        0.313_706_645_877_887_3,
        0.222_381_034_453_374_5,
        0.101_228_536_290_376_3,
    ];
    let dim = curves.dim();
    let speed = |t: f64| {
        let d1 = curves.eval(s, t).d1;
        d1[..dim].iter().map(|v| v * v).sum::<f64>().sqrt()
    };
    let rule = |a: f64, b: f64| {
        let (m, h) = (0.5 * (a + b), 0.5 * (b - a));
        X.iter()
            .zip(W)
            .map(|(x, w)| w * h * (speed(m - h * x) + speed(m + h * x)))
            .sum::<f64>()
    };
    fn adapt(
        rule: &dyn Fn(f64, f64) -> f64,
        a: f64,
        b: f64,
        whole: f64,
        tol: f64,
        depth: u32,
    ) -> f64 {
        let m = 0.5 * (a + b);
        let (l, r) = (rule(a, m), rule(m, b));
        if (l + r - whole).abs() <= tol || depth >= 40 {
            return l + r;
        }
        adapt(rule, a, m, l, tol, depth + 1) + adapt(rule, m, b, r, tol, depth + 1)
    }
    // Cut at the knots, and where a coordinate of p' (a quadratic on each knot span, found
    // from three of its values) changes sign: |p'| has a kink there in one dimension.
    let x = curves.knots(s);
    let mut cuts = vec![a, b];
    for k in 0..x.len() - 1 {
        let (x0, x1) = (x[k], x[k + 1]);
        if x1 <= a || x0 >= b {
            continue;
        }
        cuts.extend([x0, x1]);
        let [start, middle, end] = [x0, 0.5 * (x0 + x1), x1].map(|t| curves.eval(s, t).d1);
        for c in 0..dim {
            let (f0, fm, f1) = (start[c], middle[c], end[c]);
            let (c1, c2) = (4.0 * fm - 3.0 * f0 - f1, 2.0 * (f0 + f1) - 4.0 * fm);
            let roots = if c2 != 0.0 {
                let disc = c1 * c1 - 4.0 * c2 * f0;
                if disc < 0.0 {
                    vec![]
                } else {
                    let r = disc.sqrt();
                    vec![(-c1 - r) / (2.0 * c2), (-c1 + r) / (2.0 * c2)]
                }
            } else if c1 != 0.0 {
                vec![-f0 / c1]
            } else {
                vec![]
            };
            cuts.extend(roots.into_iter().map(|v| x0 + v * (x1 - x0)));
        }
    }
    cuts.retain(|&t| t >= a && t <= b);
    cuts.sort_by(f64::total_cmp);
    cuts.dedup();
    cuts.windows(2)
        .map(|w| {
            let whole = rule(w[0], w[1]);
            adapt(&rule, w[0], w[1], whole, 1e-13 * whole, 0)
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The gaps are measured, not taken on trust: the placement's own parameters pass, one
    /// of them moved by a millionth of D fails the f64 bound, and a device sample moved
    /// along its curve fails the f32 bound.
    #[test]
    fn spacing_gaps_see_a_misplaced_sample() {
        let curves = hermite::solve(random::mixed_unit(2, 24, 5));
        let d = 0.3;
        let params = super::super::spacing::parameters(&curves, d).unwrap();
        let place = |p: hermite::Parameters| Sampling::at(p, Extrapolate::Clamp);
        let eval = |s: &Sampling| hermite::cpu::evaluate(&curves, s, Derivatives::None).unwrap();
        let good = spacing_gaps(&curves, &eval(&place(params.clone())), d).unwrap();
        assert!(good.cpu.0 <= SPACING_F64, "{}", good.cpu.0);
        assert!(good.device.0 <= SPACING_F32, "{}", good.device.0);
        assert!(good.last <= 1.0 + SPACING_F64 && good.empty == 0);
        // The spline with the most samples: its second sample 1e-6 D further along.
        let s = (0..curves.len())
            .max_by_key(|&s| params.spline(s).len())
            .unwrap();
        assert!(params.spline(s).len() > 3);
        let mut values = params.values().to_vec();
        let i = params.offsets()[s] + 1;
        let speed = curves.eval(s, values[i]).d1[..2]
            .iter()
            .map(|v| v * v)
            .sum::<f64>()
            .sqrt();
        values[i] += 1e-6 * d / speed;
        let moved = hermite::Parameters::new(values, params.offsets().to_vec()).unwrap();
        let bad = spacing_gaps(&curves, &eval(&place(moved)), d).unwrap();
        assert!(
            bad.cpu.0 > 1e-7 && bad.cpu.1 == s,
            "{} at {}",
            bad.cpu.0,
            bad.cpu.1
        );
        // The device's sample 1e-4 D along the curve from where it was placed.
        let mut samples = eval(&place(params.clone()));
        let e = curves.eval(s, params.spline(s)[1]);
        for c in 0..2 {
            samples.points[i * 2 + c] += (1e-4 * d * e.d1[c] / speed) as f32;
        }
        let bad = spacing_gaps(&curves, &samples, d).unwrap();
        assert!(bad.device.0 > 5e-5 && bad.device.1 == s, "{}", bad.device.0);
        assert!(bad.cpu.0 <= SPACING_F64);
    }
}
