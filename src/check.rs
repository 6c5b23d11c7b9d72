//! GPU (or fast CPU) samples against the f64 reference, with a scale-aware tolerance.

use crate::curves::Curves;
use crate::error::Result;
use crate::samples::Samples;
use crate::sampling::{Layout, Sampling};

/// Largest accepted error of an f32 sample, relative to the magnitude of its segment's
/// control data (`max |p0|, |p1|, |h m0|, |h m1|`; for derivatives `max |p1 - p0|, |h m0|,
/// |h m1|` divided by `h`: see [`segment_scale`]).
/// Not zero because the f32 paths round the control data, the bases and seven
/// multiply-adds (each at most 2^-24 relative, about 6e-8); the sum of the bases'
/// magnitudes is at most about 1.3 (1.5 for derivatives), so the worst case is near 1e-6:
/// this leaves a margin of four.
pub const F32_TOLERANCE: f64 = 4e-6;

/// How far samples are from the reference.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Comparison {
    /// Samples compared (positions, plus derivatives when present).
    pub samples: usize,
    /// Largest absolute error.
    pub max_abs: f64,
    /// Largest error relative to the segment's scale.
    pub max_rel: f64,
    /// Spline with the largest relative error.
    pub worst_spline: usize,
    /// Samples outside [`F32_TOLERANCE`].
    pub failures: usize,
}

impl Comparison {
    /// Whether every sample is within tolerance.
    pub fn passed(&self) -> bool {
        self.failures == 0
    }

    /// Folds another comparison into this one (`offset` is added to its spline indices).
    pub fn merge(&mut self, other: &Comparison, offset: usize) {
        self.samples += other.samples;
        self.failures += other.failures;
        self.max_abs = self.max_abs.max(other.max_abs);
        if other.max_rel > self.max_rel || self.samples == other.samples {
            self.max_rel = other.max_rel;
            self.worst_spline = other.worst_spline + offset;
        }
    }
}

/// The scales samples of segment `k` of spline `s` are measured against: for positions
/// the largest magnitude of its control data (`p0`, `p1`, `h m0`, `h m1`); for derivatives
/// that of what they are made of, `p1 - p0`, `h m0` and `h m1`, over `h`. (The points
/// themselves do not enter a derivative: the evaluators form `p1 - p0` in f64 before
/// rounding, so close points far from zero keep their difference, and so must the check.)
pub fn segment_scale(curves: &Curves, s: usize, k: usize) -> (f64, f64) {
    let dim = curves.dim();
    let (x, p, m) = (curves.knots(s), curves.points(s), curves.slopes(s));
    let h = x[k + 1] - x[k];
    let largest = |values: &mut dyn Iterator<Item = f64>| {
        values.fold(f64::MIN_POSITIVE, |a, v| a.max(v.abs()))
    };
    let ends = (0..dim).flat_map(|j| [h * m[k * dim + j], h * m[(k + 1) * dim + j]]);
    let steps = (0..dim).map(|j| p[(k + 1) * dim + j] - p[k * dim + j]);
    let points = (0..dim).flat_map(|j| [p[k * dim + j], p[(k + 1) * dim + j]]);
    let derivative = largest(&mut ends.clone().chain(steps));
    (largest(&mut ends.chain(points)), derivative / h)
}

/// The scale second derivatives of segment `k` of spline `s` are measured against: the
/// magnitude of what they are made of (`p1 - p0`, `h m0`, `h m1`) times the largest
/// second-derivative basis (|H0''| = |H3''| = 6 at the ends), over `h²`. The f32 sum of
/// three products of up to 18 times that magnitude keeps its error within
/// [`F32_TOLERANCE`] of this scale.
pub fn second_derivative_scale(curves: &Curves, s: usize, k: usize) -> f64 {
    let (_, derivative) = segment_scale(curves, s, k);
    let x = curves.knots(s);
    6.0 * derivative / (x[k + 1] - x[k])
}

/// The scales a sample of spline `s` at parameter `t` in segment `k` is measured against:
/// positions, first and second derivatives ([`segment_scale`],
/// [`second_derivative_scale`]), each grown as the cubic grows beyond its segment for a
/// parameter outside it (`max(1, |u|, |u - 1|)³`).
pub fn sample_scales(curves: &Curves, sampling: &Sampling, s: usize, k: usize, t: f64) -> [f64; 3] {
    let growth = extrapolation_growth(curves, sampling, s, k, t);
    let (scale, derivative_scale) = segment_scale(curves, s, k);
    let second = second_derivative_scale(curves, s, k);
    [scale, derivative_scale, second].map(|v| v * growth)
}

/// How much larger than inside its segment a sample's values may be: `max(1, |u|,
/// |u - 1|)³` for the local parameter `u` of a given parameter (the bases are cubics in
/// `u`, so values and their rounding errors grow so beyond the segment); 1 otherwise.
fn extrapolation_growth(curves: &Curves, sampling: &Sampling, s: usize, k: usize, t: f64) -> f64 {
    let Sampling::At { extrapolate, .. } = sampling else {
        return 1.0;
    };
    let x = curves.knots(s);
    let Some(t) = extrapolate.place(x, curves.is_closed(s), t) else {
        return 1.0;
    };
    let u = (t - x[k]) / (x[k + 1] - x[k]);
    u.abs().max((u - 1.0).abs()).max(1.0).powi(3)
}

/// Compares `samples` with the f64 reference of `curves` under the same layout; samples
/// laid out for other curves, or with another sampling, are refused with an error.
pub fn compare(curves: &Curves, samples: &Samples) -> Result<Comparison> {
    let mut c = Comparison::default();
    for each in compare_each(curves, samples)? {
        c.merge(&each, 0);
    }
    Ok(c)
}

/// [`compare`], one [`Comparison`] per spline (its `worst_spline` is the spline itself).
pub fn compare_each(curves: &Curves, samples: &Samples) -> Result<Vec<Comparison>> {
    use rayon::prelude::*;
    let layout = &samples.layout;
    layout.check_matches(curves)?;
    layout.check_arrays(
        samples.points.len(),
        samples.derivatives.as_ref().map(Vec::len),
        samples.second_derivatives.as_ref().map(Vec::len),
    )?;
    let reference = crate::cpu::reference_in(curves, layout.clone())?;
    let dim = curves.dim();
    // The scales depend on the segment only, except beyond the knots at given parameters:
    // keep them from sample to sample within a segment.
    let at_parameters = matches!(layout.sampling, Sampling::At { .. });
    let spline = |s: usize| {
        let mut c = Comparison {
            worst_spline: s,
            ..Comparison::default()
        };
        let mut kept: Option<(usize, [f64; 3])> = None;
        for (i, (k, t)) in layout.parameters(curves, s).enumerate() {
            let scales = match kept {
                Some((kk, scales)) if kk == k && !at_parameters => scales,
                _ => sample_scales(curves, &layout.sampling, s, k, t),
            };
            kept = Some((k, scales));
            let [scale, derivative_scale, second_scale] = scales;
            let at = (layout.offsets[s] + i) * dim;
            let mut pairs: Vec<(f64, f64, f64)> = (0..dim)
                .map(|j| {
                    let got = f64::from(samples.points[at + j]);
                    (got, reference.points[at + j], scale)
                })
                .collect();
            if let (Some(got), Some(want)) = (&samples.derivatives, &reference.derivatives) {
                pairs.extend(
                    (0..dim).map(|j| (f64::from(got[at + j]), want[at + j], derivative_scale)),
                );
            }
            let second = (&samples.second_derivatives, &reference.second_derivatives);
            if let (Some(got), Some(want)) = second {
                pairs
                    .extend((0..dim).map(|j| (f64::from(got[at + j]), want[at + j], second_scale)));
            }
            c.samples += 1;
            let mut bad = false;
            for (got, want, scale) in pairs {
                // NaN where NaN is asked for (outside the knots under `Extrapolate::Nan`).
                let abs = if got.is_nan() && want.is_nan() {
                    0.0
                } else {
                    (got - want).abs()
                };
                let rel = if abs.is_nan() {
                    f64::INFINITY
                } else {
                    abs / scale
                };
                c.max_abs = c.max_abs.max(abs);
                c.max_rel = c.max_rel.max(rel);
                bad |= rel > F32_TOLERANCE;
            }
            c.failures += usize::from(bad);
        }
        c
    };
    Ok((0..curves.len()).into_par_iter().map(spline).collect())
}

/// The largest distance, in f64, between the curves and the polylines through their
/// samples laid out by `layout` (for [`Sampling::Tolerance`], at most its tolerance): each
/// polyline piece against the exact cubic between its two samples, sampled densely
/// ([`DENSE`] points a piece), point to piece. Returns the distance and the spline where it
/// is largest.
pub fn polyline_distance(curves: &Curves, layout: &Layout) -> Result<(f64, usize)> {
    use rayon::prelude::*;
    layout.check_matches(curves)?;
    let positions = Layout {
        derivatives: crate::Derivatives::None,
        ..layout.clone()
    };
    let reference = crate::cpu::reference_in(curves, positions)?;
    let dim = curves.dim();
    let worst = (0..curves.len())
        .into_par_iter()
        .map(|s| {
            let x = curves.knots(s);
            let ts: Vec<(usize, f64)> = layout.parameters(curves, s).collect();
            let points = reference.spline(s);
            let mut far: f64 = 0.0;
            for (i, w) in ts.windows(2).enumerate() {
                let (a, b) = (
                    &points[i * dim..(i + 1) * dim],
                    &points[(i + 1) * dim..(i + 2) * dim],
                );
                for m in 1..DENSE {
                    let t = w[0].1 + (w[1].1 - w[0].1) * m as f64 / DENSE as f64;
                    let e = curves.eval(s, t.clamp(x[0], x[x.len() - 1]));
                    far = far.max(point_to_piece(&e.value[..dim], a, b));
                }
            }
            (far, s)
        })
        .reduce(|| (0.0, 0), |p, q| if q.0 > p.0 { q } else { p });
    Ok(worst)
}

/// Points of the curve checked against each polyline piece by [`polyline_distance`].
pub const DENSE: usize = 32;

/// Distance from point `p` to the segment from `a` to `b`.
fn point_to_piece(p: &[f64], a: &[f64], b: &[f64]) -> f64 {
    let d: Vec<f64> = a.iter().zip(b).map(|(a, b)| b - a).collect();
    let dd: f64 = d.iter().map(|v| v * v).sum();
    let along: f64 = p.iter().zip(a).zip(&d).map(|((p, a), d)| (p - a) * d).sum();
    let s = if dd > 0.0 {
        (along / dd).clamp(0.0, 1.0)
    } else {
        0.0
    };
    p.iter()
        .zip(a)
        .zip(&d)
        .map(|((p, a), d)| (p - a - s * d).powi(2))
        .sum::<f64>()
        .sqrt()
}
