//! Sampling by tolerance: how many samples each segment needs, and where, so that the
//! polyline through a spline's samples stays within distance `T` of the curve.
//!
//! **The bound.** On a segment, with local parameter `u` in `[0, 1]`, the curve is
//! `c(u) = p0 + H3 (p1 - p0) + H1 d0 + H2 d1` (points' units) and `c''(u)` is affine in `u`.
//! Take a piece `[a, b]` (length `δ`) and its chord `L(u)`, the linear interpolation of
//! `c(a)` and `c(b)`. The error `e = c - L` vanishes at both ends and `e'' = c''`, so
//! `e(u) = -∫ G(u, s) c''(s) ds` with Green's function `G >= 0`, so for any linear map
//! `P`, `|P e(u)| <= ∫ G(u, s) |P c''(s)| ds`. `|P c''|` is a norm of an affine function,
//! convex, so on `[a, b]` it is at most the line `λ(s)` through its values `λa`, `λb` at
//! the ends, and `∫ G λ = w(u)`, the solution of `w'' = -λ` vanishing at both ends: with
//! `x = (u - a) / δ`, `w = δ² x (1 - x) (λa (2 - x) + λb (1 + x)) / 6
//! = δ² x (1 - x) (3 m + (λb - λa)(x - 1/2)) / 6`, `m = (λa + λb) / 2`. The two terms
//! peak at `x = 1/2` (`m / 8`) and at `x = 1/2 ± 1 / (2 √3)` (`|λb - λa| / (72 √3)`), so
//! `|P e(u)| <= B = δ² ((λa + λb) / 16 + |λb - λa| / (72 √3))` ([`SPREAD`]), which is
//! `δ² m / 8` where `|P c''|` is constant (where it is exact) and never more than
//! `δ² / 8 · max(λa, λb)`. Two cases:
//!
//! - `P = I` (the *full* bound): `|c(u) - L(u)| <= B`, and `L(u)` lies on the chord, so
//!   every curve point is within `B` of the polyline; and every chord point `L(u)` within
//!   `B` of the curve point `c(u)`.
//! - `P` = the projection orthogonal to the chord direction `d̂` (the *normal* bound, for
//!   dim >= 2): the distance from `c(u)` to the chord's *line* is `|P (c(u) - c(a))| =
//!   |P e(u)| <= B⊥`. Where the curve moves forward along the chord, `d̂ · c'(u) >= 0` on
//!   `[a, b]` (checked exactly: `d̂ · c'` is a quadratic), each curve point projects inside
//!   the chord, so it is within `B⊥` of the chord itself; and each chord point at distance
//!   `s` along it is the projection of some `c(u)` (the projection runs from 0 to `|d|`),
//!   so it is within `B⊥` of the curve. Where the curve turns back the full bound is used.
//!
//! Either way the piece and its chord are within `max(bound)` of each other in both
//! directions (Hausdorff), so a polyline whose pieces all have `bound <= T` is within `T`.
//! For dim 1 only the full bound is meaningful (the interpolation error of a function).
//!
//! **The placement.** Samples go at equal steps of `∫ sqrt(|c''⊥(u)|) du` (the normal
//! component of `c''` against the tangent `c'`; `|c''|` for dim 1), the density that makes
//! each piece's error about equal; the integral is taken on [`DENSITY_STEPS`] equal steps,
//! each at the larger of the density at its two ends (a step's midpoint can sit on an
//! inflection, where the density vanishes, and would get no samples however many the
//! segment had), and inverted piecewise-linearly. The count starts at the density's,
//! `ceil(∫ / sqrt(8 T))`; every piece is then checked against the bound above (squared and
//! as a ratio, so that for dim 2 a check takes a multiplication, no division and no square
//! root; in units of `T` where `T` is over 1, so that its square stays within f32's range
//! on the device), each walk stopping at its first piece over `T`. While a count fails it
//! grows by the square root of that piece's excess over `T` (a piece's bound goes with its
//! length squared; at least by one, at most twofold), and the count is the first of that
//! sequence that passes: not the smallest that passes (no bisection: on the benchmark
//! batch 1.3 walks a segment at `T = 1e-2`, 2.1 at `1e-3`, 2.2 at `1e-4`, the counts 7 %,
//! 4 % and 3 % over kurbo's), but a path the device's placement in f32
//! (`shaders/place.wgsl`) follows alike but where a piece ties the threshold. After
//! [`TRIES`] counts, or past [`MAX_PER_SEGMENT`], it falls back to uniform steps by the
//! full bound, `n = ceil(sqrt(max |c''| / (8 T)))`, which always passes. More than
//! [`MAX_PER_SEGMENT`] samples in one segment is an error. Pieces are checked against
//! [`checked_against`]`(T)`, a hair under `T`.

use super::parameters::Parameters;
use crate::curves::Curves;
use crate::error::{Error, Result, shortest};

/// The most samples one segment may get: a tolerance that needs more is refused.
pub const MAX_PER_SEGMENT: usize = 1 << 16;

/// Steps on which the density integral is taken.
pub const DENSITY_STEPS: usize = 16;

/// Counts tried before the uniform fallback.
pub const TRIES: usize = 24;

/// The tolerance each piece is checked against: `T` less 1/1024 of it, here in f64 as on
/// the device in f32 (`shaders/place.wgsl`), so that rounding in the bound's arithmetic
/// cannot let a piece over `T` pass, and so that the two decide alike except where a
/// piece's bound lies within rounding of this threshold.
pub fn checked_against(tolerance: f64) -> f64 {
    tolerance * (1.0 - 1.0 / 1024.0)
}

/// Refuses a tolerance that is not positive and finite.
pub fn validate(tolerance: f64) -> Result<()> {
    if tolerance > 0.0 && tolerance.is_finite() {
        Ok(())
    } else {
        Err(Error::Invalid(format!(
            "the tolerance must be positive and finite, not {}",
            shortest(tolerance)
        )))
    }
}

/// One segment in its local parameter, in f64: `c(u) = p0 + H3 dp + H1 d0 + H2 d1`.
#[derive(Debug, Clone, Copy)]
pub struct Local<const D: usize> {
    /// The first point.
    pub p0: [f64; D],
    /// The second point minus the first.
    pub dp: [f64; D],
    /// `h m0`: the first slope in local units.
    pub d0: [f64; D],
    /// `h m1`.
    pub d1: [f64; D],
}

fn norm<const D: usize>(v: [f64; D]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

fn dot<const D: usize>(a: [f64; D], b: [f64; D]) -> f64 {
    a.iter().zip(&b).map(|(x, y)| x * y).sum()
}

impl<const D: usize> Local<D> {
    /// Segment `k` of spline `s`.
    pub fn of(curves: &Curves, s: usize, k: usize) -> Self {
        let (x, p, m) = (curves.knots(s), curves.points(s), curves.slopes(s));
        let h = x[k + 1] - x[k];
        Local {
            p0: std::array::from_fn(|c| p[k * D + c]),
            dp: std::array::from_fn(|c| p[(k + 1) * D + c] - p[k * D + c]),
            d0: std::array::from_fn(|c| h * m[k * D + c]),
            d1: std::array::from_fn(|c| h * m[(k + 1) * D + c]),
        }
    }

    /// `c(u)`.
    pub fn at(&self, u: f64) -> [f64; D] {
        let v = u - 1.0;
        let (h1, h2, h3) = (u * v * v, u * u * v, u * u * (3.0 - 2.0 * u));
        std::array::from_fn(|c| self.p0[c] + h3 * self.dp[c] + h1 * self.d0[c] + h2 * self.d1[c])
    }

    /// `c'(u)`.
    pub fn d1(&self, u: f64) -> [f64; D] {
        let (h1, h2, h3) = (
            (u - 1.0) * (3.0 * u - 1.0),
            u * (3.0 * u - 2.0),
            6.0 * u * (1.0 - u),
        );
        std::array::from_fn(|c| h3 * self.dp[c] + h1 * self.d0[c] + h2 * self.d1[c])
    }

    /// `c''(u)`, affine in `u`.
    pub fn d2(&self, u: f64) -> [f64; D] {
        let (h1, h2, h3) = (6.0 * u - 4.0, 6.0 * u - 2.0, 6.0 - 12.0 * u);
        std::array::from_fn(|c| h3 * self.dp[c] + h1 * self.d0[c] + h2 * self.d1[c])
    }

    /// The bound of the module's proof on the distance between the piece `[a, b]` and its
    /// chord.
    pub fn piece_bound(&self, a: f64, b: f64) -> f64 {
        let poly = Poly::of(self, 1.0);
        let (num, den) = poly.bound_ratio(&poly.ends(a), &poly.ends(b));
        (num / den).sqrt()
    }

    /// The local parameters of the segment's samples within `tolerance` (the first is 0;
    /// the segment's end, `u = 1`, is the next segment's first sample), into `out`.
    /// Refused with the count it would need when that is over [`MAX_PER_SEGMENT`].
    pub fn place(&self, tolerance: f64, out: &mut Vec<f64>) -> std::result::Result<(), usize> {
        let tolerance = checked_against(tolerance);
        // In units of the tolerance where it is over 1 (the segment scaled by its inverse),
        // so that its square stays within the device's f32 however large it is; below 1 it
        // can only underflow, where every piece fails and the count falls back to uniform
        // steps, which pass (as on the device, `scaled` in shaders/place.wgsl).
        let scale = (1.0 / tolerance).min(1.0);
        let unit = tolerance * scale;
        let squared = unit * unit;
        let poly = Poly::of(self, scale);
        let edges: [f64; DENSITY_STEPS + 1] =
            std::array::from_fn(|i| poly.density(i as f64 / DENSITY_STEPS as f64));
        let mut cumulative = [0.0; DENSITY_STEPS + 1];
        for i in 0..DENSITY_STEPS {
            let step = edges[i].max(edges[i + 1]);
            cumulative[i + 1] = cumulative[i] + step / DENSITY_STEPS as f64;
        }
        let total = cumulative[DENSITY_STEPS];
        let cumulative = Cumulative::new(cumulative);
        // The walk of n samples, placed into `out`: it stops at the first piece whose
        // bound (squared) is past `stop`, returning it, else 0.
        let walk = |n: usize, stop: f64, out: &mut Vec<f64>| {
            out.clear();
            out.push(0.0);
            let mut cursor = 0;
            let mut ends = poly.ends(0.0);
            let each = total / n as f64;
            for j in 1..=n {
                let u = if j < n {
                    cumulative.invert(&mut cursor, each * j as f64)
                } else {
                    1.0
                };
                let next = poly.ends(u);
                let (num, den) = poly.bound_ratio(&ends, &next);
                if num > stop * den {
                    return num / den;
                }
                if j < n {
                    out.push(u);
                }
                ends = next;
            }
            0.0
        };
        // From the density's count, each count that fails grown by the root of its first
        // failing piece's excess (a piece's bound goes with its length
        // squared; at least by one, at most twofold): the count is the first of that
        // sequence that passes, which the device's f32 follows alike but where a piece
        // ties the threshold.
        let first = ((total / (8.0 * unit).sqrt()).ceil() as usize).max(1);
        let mut n = first;
        for _ in 0..TRIES {
            if n > MAX_PER_SEGMENT {
                break;
            }
            let w = walk(n, squared, out);
            if w <= squared {
                return Ok(());
            }
            let grown = (n as f64 * (w / squared).sqrt().sqrt().min(2.0)).ceil() as usize;
            n = grown.max(n + 1);
        }
        let most = norm(self.d2(0.0)).max(norm(self.d2(1.0)));
        let n = ((most / (8.0 * tolerance)).sqrt().ceil() as usize).max(1);
        if n > MAX_PER_SEGMENT {
            return Err(n);
        }
        out.clear();
        out.extend((0..n).map(|j| j as f64 / n as f64));
        Ok(())
    }
}

/// A segment in the power basis, relative to its first point and scaled (by the inverse
/// of a tolerance over 1, for a placement): `(c(u) - p0) scale = ((C3 u + C2) u + C1) u`.
/// Differences of points (the chords) are then formed without `p0`, which only rounds
/// them when it is large.
struct Poly<const D: usize> {
    c1: [f64; D],
    c2: [f64; D],
    c3: [f64; D],
}

/// What a piece bound needs at one end of a piece: its parameter, point (less `p0`),
/// `c'`, `c''` and `|c''|²`.
struct Ends<const D: usize> {
    u: f64,
    point: [f64; D],
    d1: [f64; D],
    d2: [f64; D],
    d2_squared: f64,
}

impl<const D: usize> Poly<D> {
    fn of(l: &Local<D>, scale: f64) -> Self {
        Poly {
            c1: l.d0.map(|v| v * scale),
            c2: std::array::from_fn(|c| (3.0 * l.dp[c] - 2.0 * l.d0[c] - l.d1[c]) * scale),
            c3: std::array::from_fn(|c| (l.d0[c] + l.d1[c] - 2.0 * l.dp[c]) * scale),
        }
    }

    fn d1(&self, u: f64) -> [f64; D] {
        std::array::from_fn(|c| (3.0 * self.c3[c] * u + 2.0 * self.c2[c]) * u + self.c1[c])
    }

    fn d2(&self, u: f64) -> [f64; D] {
        std::array::from_fn(|c| 6.0 * self.c3[c] * u + 2.0 * self.c2[c])
    }

    fn ends(&self, u: f64) -> Ends<D> {
        let d2 = self.d2(u);
        Ends {
            u,
            point: std::array::from_fn(|c| ((self.c3[c] * u + self.c2[c]) * u + self.c1[c]) * u),
            d1: self.d1(u),
            d2,
            d2_squared: dot(d2, d2),
        }
    }

    /// `sqrt(|c''⊥(u)|)`: the normal component of `c''` against the tangent `c'` (`|c''|`
    /// for dim 1).
    fn density(&self, u: f64) -> f64 {
        let a = self.d2(u);
        let aa = dot(a, a);
        if D == 1 {
            return aa.sqrt().sqrt();
        }
        let t = self.d1(u);
        let tt = dot(t, t);
        let normal = if tt > 0.0 {
            (aa - dot(a, t).powi(2) / tt).max(0.0)
        } else {
            aa
        };
        normal.sqrt().sqrt()
    }

    /// The square of the bound of the module's proof on the distance between the piece
    /// `[a.u, b.u]` and its chord, as a ratio `(num, den)` with `den > 0`: for dim 2 no
    /// square root and no division, so that a check against a threshold costs a
    /// multiplication.
    #[inline(always)]
    fn bound_ratio(&self, a: &Ends<D>, b: &Ends<D>) -> (f64, f64) {
        let delta = b.u - a.u;
        let k = delta * delta;
        let full = || {
            let m = spread(a.d2_squared.sqrt(), b.d2_squared.sqrt());
            ((k * m).powi(2), 1.0)
        };
        if D == 1 {
            return full();
        }
        let d: [f64; D] = std::array::from_fn(|c| b.point[c] - a.point[c]);
        let dd = dot(d, d);
        if dd.is_nan() || dd <= 0.0 {
            return full();
        }
        let (ca, cb) = (a.d2, b.d2);
        // d · c'(u) >= 0 on [a, b]: at both ends, and at the minimum of this quadratic,
        // where its derivative d · c'' (affine, ga at a, gb at b) rises through zero:
        // there it is qa - δ ga² / (2 (gb - ga)).
        let (ga, gb) = (dot(d, ca), dot(d, cb));
        let (qa, qb) = (dot(d, a.d1), dot(d, b.d1));
        if qa < 0.0 || qb < 0.0 || (ga < 0.0 && gb > 0.0 && 2.0 * qa * (gb - ga) < delta * ga * ga)
        {
            return full();
        }
        if D == 2 {
            // |P v| |d| = |v × d|: no cancellation, no square root.
            let cross = |v: [f64; D]| (v[0] * d[1] - v[1] * d[0]).abs();
            return ((k * spread(cross(ca), cross(cb))).powi(2), dd);
        }
        // |P v|² with P the projection off d, formed as a vector (no cancellation).
        let inverse = 1.0 / dd;
        let perp = |v: [f64; D], along: f64| {
            let s = along * inverse;
            (0..D)
                .map(|c| (v[c] - s * d[c]).powi(2))
                .sum::<f64>()
                .sqrt()
        };
        ((k * spread(perp(ca, ga), perp(cb, gb))).powi(2), 1.0)
    }
}

/// `(λa + λb) / 16 + |λb − λa| / (72 √3)`: the module's bound over `δ²` for a piece whose
/// `|P c''|` is `λa` and `λb` at its ends.
#[inline(always)]
fn spread(la: f64, lb: f64) -> f64 {
    (la + lb) * (1.0 / 16.0) + (lb - la).abs() * SPREAD
}

/// `1 / (72 √3)`: the largest of `x (1 − x) (x − 1/2) / 6` on `[0, 1]`.
pub const SPREAD: f64 = 0.008_018_753_738_744_803;

/// The cumulative density on [`DENSITY_STEPS`] steps, with each step's reciprocal width
/// (0 for an empty step), inverted piecewise-linearly.
struct Cumulative {
    at: [f64; DENSITY_STEPS + 1],
    inverse: [f64; DENSITY_STEPS],
}

impl Cumulative {
    fn new(at: [f64; DENSITY_STEPS + 1]) -> Self {
        let inverse = std::array::from_fn(|i| {
            let width = at[i + 1] - at[i];
            if width > 0.0 { 1.0 / width } else { 0.0 }
        });
        Cumulative { at, inverse }
    }

    /// The `u` at which the cumulative density reaches `target`: in the first step whose
    /// end reaches it (the last step taking any rounding beyond), looked for from
    /// `cursor`, the step the last target fell in (targets come in increasing order
    /// within a walk).
    fn invert(&self, cursor: &mut usize, target: f64) -> f64 {
        if target <= 0.0 {
            return 0.0;
        }
        while *cursor + 1 < DENSITY_STEPS && self.at[*cursor + 1] < target {
            *cursor += 1;
        }
        let i = *cursor;
        let within = (target - self.at[i]) * self.inverse[i];
        ((i as f64 + within.clamp(0.0, 1.0)) / DENSITY_STEPS as f64).min(1.0)
    }
}

/// The error for segment `k` of spline `s`, which needs more than [`MAX_PER_SEGMENT`]
/// samples for `tolerance` (the count, saturated far past it, is not named).
pub(crate) fn too_many(s: usize, k: usize, tolerance: f64) -> Error {
    Error::Invalid(format!(
        "spline {s}: segment {k} needs more than {MAX_PER_SEGMENT} samples for tolerance {}",
        shortest(tolerance)
    ))
}

/// Where every sample of a batch sampled within a tolerance lies: the knot parameter of
/// every sample, per spline, and `segments[g]`, the first sample of the batch's segment `g`
/// (segments numbered spline after spline; the last of a spline also holds its final
/// knot), then the total.
#[derive(Debug, Clone, PartialEq)]
pub struct Placement {
    /// Knot parameter of every sample, per spline.
    pub parameters: Parameters,
    /// First sample of every segment, then the total.
    pub segments: Vec<usize>,
}

/// Splines placed by one parallel task.
const SPLINES_PER_TASK: usize = 256;

/// Places the samples of every segment of `curves` within `tolerance`, in parallel.
pub fn place(curves: &Curves, tolerance: f64) -> Result<Placement> {
    use rayon::prelude::*;
    validate(tolerance)?;
    // Per run of splines its samples' knot parameters and each segment's count, the local
    // parameters of a segment going through a buffer kept per task; then each run's
    // parameters copied into place, in parallel.
    let firsts: Vec<usize> = (0..curves.len()).step_by(SPLINES_PER_TASK).collect();
    let runs: Vec<Result<(Vec<f64>, Vec<usize>)>> = firsts
        .par_iter()
        .map(|&first| {
            let mut u = Vec::new();
            let (mut t, mut counts) = (Vec::new(), Vec::new());
            for s in first..(first + SPLINES_PER_TASK).min(curves.len()) {
                let x = curves.knots(s);
                let segments = curves.segments(s);
                for k in 0..segments {
                    crate::with_dim!(curves.dim(), D => Local::<D>::of(curves, s, k).place(tolerance, &mut u))
                        .map_err(|_| too_many(s, k, tolerance))?;
                    let h = x[k + 1] - x[k];
                    t.extend(u.iter().map(|u| x[k] + u * h));
                    if k + 1 == segments {
                        t.push(x[k + 1]);
                    }
                    counts.push(u.len() + usize::from(k + 1 == segments));
                }
            }
            Ok((t, counts))
        })
        .collect();
    let runs = runs.into_iter().collect::<Result<Vec<_>>>()?;
    let mut segment_starts = Vec::with_capacity(curves.total_segments() + 1);
    segment_starts.push(0);
    let mut total = 0;
    for (_, counts) in &runs {
        for c in counts {
            total += c;
            segment_starts.push(total);
        }
    }
    let spline_starts: Vec<usize> = (0..=curves.len())
        .map(|s| segment_starts[curves.node_offsets()[s] - s])
        .collect();
    let mut t = vec![0.0; total];
    let mut pieces = Vec::with_capacity(runs.len());
    let mut rest = &mut t[..];
    for (ts, _) in &runs {
        let (head, tail) = std::mem::take(&mut rest).split_at_mut(ts.len());
        pieces.push((head, ts));
        rest = tail;
    }
    pieces
        .into_par_iter()
        .for_each(|(to, from)| to.copy_from_slice(from));
    Ok(Placement {
        parameters: Parameters::new(t, spline_starts)?,
        segments: segment_starts,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A straight segment needs one sample whatever the tolerance; a quarter-circle-like
    /// arc needs more as the tolerance shrinks, and every piece meets the bound.
    #[test]
    fn counts_follow_the_curvature() {
        let line = Local::<2> {
            p0: [0.0, 0.0],
            dp: [1.0, 1.0],
            d0: [0.3, 0.3],
            d1: [2.0, 2.0],
        };
        let mut u = Vec::new();
        line.place(1e-9, &mut u).unwrap();
        assert_eq!(u, [0.0], "a straight segment, even with uneven speed");
        let arc = Local::<2> {
            p0: [1.0, 0.0],
            dp: [-1.0, 1.0],
            d0: [0.0, std::f64::consts::FRAC_PI_2],
            d1: [-std::f64::consts::FRAC_PI_2, 0.0],
        };
        let mut last = 0;
        for t in [1e-1, 1e-2, 1e-3, 1e-4, 1e-6] {
            arc.place(t, &mut u).unwrap();
            assert!(u.len() >= last, "{t}: {} samples after {last}", u.len());
            last = u.len();
            for j in 0..u.len() {
                let b = u.get(j + 1).copied().unwrap_or(1.0);
                assert!(arc.piece_bound(u[j], b) <= t);
            }
        }
        assert!(last > 100, "{last} samples at 1e-6");
        assert!(
            arc.place(1e-30, &mut u).is_err(),
            "over the most per segment"
        );
    }

    /// The piece bound is over the distance between a piece and its chord (measured
    /// densely) on random segments and pieces, and never over the earlier bound
    /// `δ²/8 · max |P c''|`; where `|P c''|` differs between the ends it is well under it.
    #[test]
    fn the_piece_bound_holds_and_is_tighter() {
        let mut rng = crate::testing::random::Rng::new(5);
        let mut r = || rng.uniform(-1.0, 1.0);
        let (mut ratio_sum, mut pieces) = (0.0, 0);
        for _ in 0..2000 {
            let l = Local::<2> {
                p0: [r(), r()],
                dp: [r(), r()],
                d0: [3.0 * r(), 3.0 * r()],
                d1: [3.0 * r(), 3.0 * r()],
            };
            let (x, y) = (0.5 * (r() + 1.0), 0.5 * (r() + 1.0));
            let (a, b) = (x.min(y), x.max(y));
            if b - a < 1e-3 {
                continue;
            }
            let bound = l.piece_bound(a, b);
            let (ca, cb) = (l.at(a), l.at(b));
            let far = (0..=256)
                .map(|j| {
                    let p = l.at(a + (b - a) * f64::from(j) / 256.0);
                    let d = [cb[0] - ca[0], cb[1] - ca[1]];
                    let dd = d[0] * d[0] + d[1] * d[1];
                    let s = (((p[0] - ca[0]) * d[0] + (p[1] - ca[1]) * d[1]) / dd).clamp(0.0, 1.0);
                    (p[0] - ca[0] - s * d[0]).hypot(p[1] - ca[1] - s * d[1])
                })
                .fold(0.0, f64::max);
            assert!(
                far <= bound * (1.0 + 1e-12),
                "{l:?} [{a}, {b}]: {far} over {bound}"
            );
            let old = (b - a).powi(2) / 8.0 * norm(l.d2(a)).max(norm(l.d2(b)));
            assert!(
                bound <= old * (1.0 + 1e-12),
                "{bound} over the earlier {old}"
            );
            ratio_sum += bound / old;
            pieces += 1;
        }
        let mean = ratio_sum / f64::from(pieces);
        assert!(mean < 0.9, "on average {mean} of the earlier bound");
    }

    #[test]
    fn tolerances_must_be_positive_and_finite() {
        for t in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(validate(t).is_err(), "{t}");
        }
        assert!(validate(1e-300).is_ok());
    }
}
