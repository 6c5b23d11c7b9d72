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
//! **The placement** is a walk along the segment: from its last sample `a` it tries a
//! piece `[a, a + step]` (to the segment's end where that is nearer), checks its bound
//! (squared and as a ratio, so that for dim 2 a check takes a multiplication, no
//! division and no square root; in units of `T` where `T` is over 1, so that its square
//! stays within f32's range on the device) and keeps its end as the next sample where it
//! passes. Either way the next step is the tried piece's length times
//! `sqrt(AIM T / bound)` (a piece's bound goes with its length squared; [`AIM`] a little
//! under 1, so that a step from a piece that failed passes where the curvature is even;
//! at most [`GROWTH`], at least [`SHRINK`], in f32 as on the device); the first is the
//! length whose bound would be `AIM T` where `|c''⊥|` (the normal component of `c''`
//! against the tangent `c'`; `|c''|` for dim 1) is its value at 0 throughout. Each sample
//! takes one evaluation where the step's guess is right (1.3 tries a sample on the
//! benchmark batch at `T = 1e-3`, its count 3 % over kurbo's), and a walk's tries depend on
//! nothing else, so in dim 2 eight walk at once in SIMD lanes (`tolerance/lanes.rs`, the
//! same arithmetic). Each try forms the curve's point at its end, so the walk's points are
//! kept as the samples' positions ([`place_evaluated`]): nothing is evaluated twice. The
//! device walks alike in f32 (`shaders/place.wgsl`) and decides as
//! here but where a piece's bound ties the threshold. After [`MAX_TRIES`] tries it falls
//! back to uniform steps by the full bound, `n = ceil(sqrt(max |c''| / (8 T)))`, which
//! always passes. More than [`MAX_PER_SEGMENT`] samples in one segment is an error.
//! Pieces are checked against [`checked_against`]`(T)`, a hair under `T`.

mod lanes;

use super::parameters::Parameters;
use crate::curves::Curves;
use crate::error::{Error, Result, shortest};

/// The most samples one segment may get: a tolerance that needs more is refused.
pub const MAX_PER_SEGMENT: usize = 1 << 16;

/// The bound each step aims at, as a share of the tolerance.
pub const AIM: f64 = 0.98;

/// The most a step may grow from one piece to the next, and shrink from one try to the
/// next.
pub const GROWTH: f32 = 2.0;
/// See [`GROWTH`].
pub const SHRINK: f32 = 1.0 / 16.0;

/// Pieces tried in one segment (passing or not) before the uniform fallback.
pub const MAX_TRIES: usize = 4 * MAX_PER_SEGMENT;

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
        // can only underflow, where pieces fail and the walk falls back to uniform steps,
        // which pass (as on the device, `scaled` in shaders/place.wgsl).
        let scale = (1.0 / tolerance).min(1.0);
        let unit = tolerance * scale;
        let squared = unit * unit;
        let poly = Poly::of(self, scale);
        out.clear();
        out.push(0.0);
        let mut a = poly.ends(0.0);
        let mut step = first_step(poly.normal(&a), unit);
        for _ in 0..MAX_TRIES {
            let u = if step >= 1.0 - a.u { 1.0 } else { a.u + step };
            let b = poly.ends(u);
            let (num, den) = poly.bound_ratio(&a, &b);
            let passes = num <= squared * den;
            step = (u - a.u) * next_step(num / (squared * den));
            if passes {
                if u == 1.0 {
                    return Ok(());
                }
                if out.len() == MAX_PER_SEGMENT {
                    return Err(out.len() + 1);
                }
                out.push(u);
                a = b;
            }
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

/// The step tried first from `u = 0`: the length of a piece whose bound is
/// [`AIM`] of the tolerance where `|c''⊥|` is `normal` throughout (`δ² normal / 8`).
fn first_step(normal: f64, unit: f64) -> f64 {
    (AIM * 8.0 * unit / normal).sqrt().min(1.0)
}

/// The factor from a piece's length to the next one tried, from `ratio`, the piece's
/// bound over the tolerance, squared: a piece's bound goes with its length squared, so the
/// length at which it would be [`AIM`] of the tolerance; at most [`GROWTH`] times the
/// piece, at least [`SHRINK`] (also where the ratio is NaN). In f32, as on the device: a
/// step is a guess, which the next piece's check decides on.
#[inline(always)]
fn next_step(ratio: f64) -> f64 {
    let r = ratio as f32;
    let f = AIM_ROOT / r.sqrt().sqrt();
    // Not `clamp`, which keeps a NaN.
    f64::from(if f >= SHRINK { f.min(GROWTH) } else { SHRINK })
}

/// `sqrt(AIM)`.
const AIM_ROOT: f32 = 0.989_949_46;

// Under 1, so that a step from a failed piece passes where the bound goes with `δ²`.
const _: () = assert!(AIM < 1.0);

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
#[derive(Clone, Copy)]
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

    /// `|c''⊥|` at an end: the normal component of `c''` against the tangent `c'` (`|c''|`
    /// for dim 1).
    fn normal(&self, e: &Ends<D>) -> f64 {
        let aa = e.d2_squared;
        if D == 1 {
            return aa.sqrt();
        }
        let tt = dot(e.d1, e.d1);
        let normal = if tt > 0.0 {
            (aa - dot(e.d2, e.d1).powi(2) / tt).max(0.0)
        } else {
            aa
        };
        normal.sqrt()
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
    walk_batch(curves, tolerance, false).map(|(placement, _)| placement)
}

/// [`place`], and every sample's position in f32 (`dim` a sample), formed in f64 by the
/// walk that placed it: the fast path's positions at placed parameters without
/// evaluating the curves again.
pub fn place_evaluated(curves: &Curves, tolerance: f64) -> Result<(Placement, Vec<f32>)> {
    walk_batch(curves, tolerance, true)
}

/// One run of splines' share of a placement: its samples' knot parameters, their
/// positions where asked for, and each segment's count.
#[derive(Default)]
struct Run {
    t: Vec<f64>,
    points: Vec<f32>,
    counts: Vec<usize>,
}

impl Run {
    /// A run of `samples` samples in `segments` segments, with room for positions of
    /// `dim` coordinates where given.
    fn with_capacity(samples: usize, segments: usize, dim: Option<usize>) -> Self {
        Run {
            t: Vec::with_capacity(samples),
            points: Vec::with_capacity(dim.map_or(0, |d| d * samples)),
            counts: Vec::with_capacity(segments),
        }
    }

    /// Segment `k` of spline `s`: the knot parameters of its samples at local parameters
    /// `u`, and, where `points`, their positions from `at` (sample `j` at `u[j]`); the
    /// spline's last segment also holds its final knot and point.
    fn emit<const D: usize>(
        &mut self,
        curves: &Curves,
        (s, k): (usize, usize),
        u: impl ExactSizeIterator<Item = f64>,
        points: Option<impl Iterator<Item = [f64; D]>>,
    ) {
        let x = curves.knots(s);
        let h = x[k + 1] - x[k];
        let n = u.len();
        self.t.extend(u.map(|u| x[k] + u * h));
        let last = k + 1 == curves.segments(s);
        if let Some(points) = points {
            self.points.extend(points.flat_map(|p| p.map(|v| v as f32)));
            if last {
                let p = curves.points(s);
                self.points
                    .extend(p[p.len() - D..].iter().map(|&v| v as f32));
            }
        }
        if last {
            self.t.push(x[k + 1]);
        }
        self.counts.push(n + usize::from(last));
    }

    /// [`Run::emit`] of segment `owner` placed one segment at a time, at local parameters
    /// `u`, its positions (where `points`) from its `local` form.
    fn emit_alone<const D: usize>(
        &mut self,
        curves: &Curves,
        owner: (usize, usize),
        local: &Local<D>,
        u: &[f64],
        points: bool,
    ) {
        let at = u.iter().map(|&u| local.at(u));
        self.emit(curves, owner, u.iter().copied(), points.then_some(at));
    }
}

/// Places (and, where `points`, evaluates) every segment of `curves`, in parallel: per
/// run of splines its samples and counts, walked through lane buffers kept per thread;
/// then each run's share copied into place, in parallel.
fn walk_batch(curves: &Curves, tolerance: f64, points: bool) -> Result<(Placement, Vec<f32>)> {
    use rayon::prelude::*;
    validate(tolerance)?;
    let dim = curves.dim();
    let firsts: Vec<usize> = (0..curves.len()).step_by(SPLINES_PER_TASK).collect();
    let runs: Vec<Result<Run>> = firsts
        .par_iter()
        .map_init(lanes::Buffers::default, |buffers, &first| {
            let splines = first..(first + SPLINES_PER_TASK).min(curves.len());
            // Each spline's last segment also holds its final knot.
            let finals = splines.len();
            let owners: Vec<(usize, usize)> = splines
                .flat_map(|s| (0..curves.segments(s)).map(move |k| (s, k)))
                .collect();
            let mut u = Vec::new();
            if dim != 2 {
                let mut run = Run::default();
                for &(s, k) in &owners {
                    crate::with_dim!(dim, D => {
                        let local = Local::<D>::of(curves, s, k);
                        local.place(tolerance, &mut u).map_err(|_| too_many(s, k, tolerance))?;
                        run.emit_alone(curves, (s, k), &local, &u, points);
                    });
                }
                return Ok(run);
            }
            let locals: Vec<Local<2>> = owners
                .iter()
                .map(|&(s, k)| Local::of(curves, s, k))
                .collect();
            let walked = lanes::walk(&locals, tolerance, buffers);
            // Walks the lanes left unfinished, one segment at a time; then the run's
            // exact size, so that its arrays are allocated once.
            let mut alone = Vec::new();
            for (i, w) in walked.iter().enumerate() {
                if w.len.is_none() {
                    let (s, k) = owners[i];
                    locals[i]
                        .place(tolerance, &mut u)
                        .map_err(|_| too_many(s, k, tolerance))?;
                    alone.push(std::mem::take(&mut u));
                }
            }
            let samples = walked.iter().filter_map(|w| w.len).sum::<usize>()
                + alone.iter().map(Vec::len).sum::<usize>()
                + finals;
            let mut run = Run::with_capacity(samples, owners.len(), points.then_some(2));
            let mut alone = alone.iter();
            // The walk's points are `(c(u) - p0) scale`.
            let unscale = checked_against(tolerance).max(1.0);
            for ((w, &owner), local) in walked.iter().zip(&owners).zip(&locals) {
                match buffers.placed(w) {
                    Some(placed) => {
                        let at = placed
                            .iter()
                            .map(|q| [0, 1].map(|c| local.p0[c] + q[1 + c] * unscale));
                        run.emit(
                            curves,
                            owner,
                            placed.iter().map(|q| q[0]),
                            points.then_some(at),
                        );
                    }
                    None => {
                        let u = alone.next().expect("walked alone");
                        run.emit_alone(curves, owner, local, u, points);
                    }
                }
            }
            Ok(run)
        })
        .collect();
    let runs = runs.into_iter().collect::<Result<Vec<_>>>()?;
    let mut segment_starts = Vec::with_capacity(curves.total_segments() + 1);
    segment_starts.push(0);
    let mut total = 0;
    for run in &runs {
        for c in &run.counts {
            total += c;
            segment_starts.push(total);
        }
    }
    let spline_starts: Vec<usize> = (0..=curves.len())
        .map(|s| segment_starts[curves.node_offsets()[s] - s])
        .collect();
    let t = gathered(&runs, total, |run| &run.t);
    let positions = if points {
        crate::memory::ensure_fits("the samples", total as u128 * dim as u128 * 4)?;
        gathered(&runs, total * dim, |run| &run.points)
    } else {
        Vec::new()
    };
    let placement = Placement {
        parameters: Parameters::new(t, spline_starts)?,
        segments: segment_starts,
    };
    Ok((placement, positions))
}

/// The runs' shares of one array (`len` values in all) copied into place, in parallel.
fn gathered<T: Copy + Default + Send + Sync>(
    runs: &[Run],
    len: usize,
    share: impl Fn(&Run) -> &Vec<T> + Sync,
) -> Vec<T> {
    use rayon::prelude::*;
    let mut all = crate::memory::zeroed_vec(len);
    let mut pieces = Vec::with_capacity(runs.len());
    let mut rest = &mut all[..];
    for run in runs {
        let (head, tail) = std::mem::take(&mut rest).split_at_mut(share(run).len());
        pieces.push((head, run));
        rest = tail;
    }
    pieces
        .into_par_iter()
        .for_each(|(to, run)| to.copy_from_slice(share(run)));
    all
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

    /// The eight-lane walk places every segment as the one-segment walk does, bit for bit,
    /// and its points are the curve's at the placed parameters:
    /// random segments (some straight, some with a cusp or loop), tolerances over and
    /// under 1, and lanes refilled as their segments end.
    #[test]
    fn lanes_walk_as_one_segment_does() {
        let mut rng = crate::testing::random::Rng::new(9);
        let mut r = || rng.uniform(-1.0, 1.0);
        let mut segments: Vec<Local<2>> = (0..300)
            .map(|i| {
                let size = [1e-3, 1.0, 1e3][i % 3];
                Local::<2> {
                    p0: [r() * size, r() * size],
                    dp: [r() * size, r() * size],
                    d0: [3.0 * r() * size, 3.0 * r() * size],
                    d1: [3.0 * r() * size, 3.0 * r() * size],
                }
            })
            .collect();
        // Straight, and a cusp (c' vanishes inside: tangents 3 (b1 - b0) and 3 (b3 - b2)
        // of the Bézier (0, 0), (1, 1), (0, 1), (1, 0)).
        segments.push(Local {
            p0: [0.0, 0.0],
            dp: [1.0, 1.0],
            d0: [0.3, 0.3],
            d1: [2.0, 2.0],
        });
        segments.push(Local {
            p0: [0.0, 0.0],
            dp: [1.0, 0.0],
            d0: [3.0, 3.0],
            d1: [3.0, -3.0],
        });
        let all = segments.len();
        for (t, n) in [
            (1e-1, all),
            (1e-3, all),
            (1e-5, all),
            (10.0, all),
            (1e-3, 3),
            (1e-3, 1),
        ] {
            // Fewer segments than lanes, too.
            let segments = &segments[segments.len() - n..];
            // As the processor's walk (AVX2 where it has it) and as the portable one,
            // each twice, the second time into the buffers the first left.
            for walk in [lanes::walk, lanes::walk_portable] {
                let mut buffers = lanes::Buffers::default();
                let _ = walk(segments, t, &mut buffers);
                let walked = walk(segments, t, &mut buffers);
                let unscale = checked_against(t).max(1.0);
                let mut one = Vec::new();
                let mut compared = 0;
                for (i, (w, s)) in walked.iter().zip(segments).enumerate() {
                    if s.place(t, &mut one).is_err() {
                        // Refused: the lanes stop there.
                        break;
                    }
                    let placed = buffers
                        .placed(w)
                        .expect("every walk before a refusal finished");
                    let u: Vec<f64> = placed.iter().map(|q| q[0]).collect();
                    assert_eq!(u, one, "{t}: {i}");
                    // Each sample's point, as the curve's at its parameter.
                    let size = [s.p0, s.dp, s.d0, s.d1]
                        .iter()
                        .flatten()
                        .fold(0f64, |m, v| m.max(v.abs()));
                    for (q, &u) in placed.iter().zip(&one) {
                        let exact = s.at(u);
                        for c in 0..2 {
                            let p = s.p0[c] + q[1 + c] * unscale;
                            assert!(
                                (p - exact[c]).abs() <= 1e-14 * size,
                                "{t}: {i} at {u}: {p} against {exact:?}"
                            );
                        }
                    }
                    compared += 1;
                }
                assert!(compared > 20.min(n - 1), "{t}: {compared} compared");
            }
        }
    }

    #[test]
    fn the_aim_root_is_the_f32_root_of_the_aim() {
        assert_eq!(AIM_ROOT, AIM.sqrt() as f32);
    }

    #[test]
    fn tolerances_must_be_positive_and_finite() {
        for t in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(validate(t).is_err(), "{t}");
        }
        assert!(validate(1e-300).is_ok());
    }
}
