//! Arc length: `∫ |p'(x)| dx` over each spline's knots (a periodic spline's closed loop),
//! in f64, and its inverse, the knot parameter at a given length. Each segment is
//! measured in its own parameter `u` in [0, 1], where `dp/du` is a quadratic per coordinate:
//!
//! - in one dimension the length is the total variation of `p`, exact: `|Δp|` summed
//!   between the zeros of `dp/du`;
//! - in two, Gauss–Legendre rules sized by where the roots of `dp/du` lie (see [`planar`]);
//! - in three and four, the 8-point rule on the pieces between the zeros of each
//!   coordinate of `dp/du`, halved where the halves disagree with the whole by more than
//!   1e-14 relative (looser, the halving can stop early beside a near-cusp).

mod planar;

use rayon::prelude::*;

use crate::batch::MAX_DIM;
use crate::curves::Curves;

/// Agreement of halves with their whole that ends the halving in three and four dimensions.
const RELATIVE: f64 = 1e-14;
/// Halvings at most (a segment is then cut in 2^30 pieces where it needs it).
const MAX_DEPTH: u32 = 30;

/// One segment in its own parameter `u` in [0, 1]: `p(u) = H0 p0 + H1 d0 + H2 d1 + H3 p1`
/// per coordinate, slopes scaled by the knot gap, so that `|dp/du| du = |p'(x)| dx`; kept
/// as the coefficients of `dp/du = a u² + b u + e` (the Hermite bases' derivatives
/// gathered), one `[a, b, e]` per coordinate.
struct Segment {
    q: [[f64; 3]; MAX_DIM],
    h: f64,
    d: usize,
    /// In two dimensions, the roots of `x' + i y'`.
    roots: planar::Roots,
}

impl Segment {
    fn new(curves: &Curves, s: usize, k: usize) -> Segment {
        let mut seg = Segment::unsolved(curves, s, k);
        if seg.d == 2 {
            seg.roots = planar::roots(&seg.planar());
        }
        seg
    }

    /// [`Segment::new`] without the roots, for a segment whose length is found otherwise (in
    /// two dimensions, by [`planar::Gather`]) or that has none (not in two).
    fn unsolved(curves: &Curves, s: usize, k: usize) -> Segment {
        let (x, p, m, d) = (
            curves.knots(s),
            curves.points(s),
            curves.slopes(s),
            curves.dim(),
        );
        let h = x[k + 1] - x[k];
        let mut q = [[0.0; 3]; MAX_DIM];
        for (c, q) in q.iter_mut().enumerate().take(d) {
            let (p0, p1) = (p[k * d + c], p[(k + 1) * d + c]);
            let (d0, d1) = (h * m[k * d + c], h * m[(k + 1) * d + c]);
            // H0' = 6u² - 6u, H1' = 3u² - 4u + 1, H2' = 3u² - 2u, H3' = 6u - 6u².
            *q = [
                6.0 * (p0 - p1) + 3.0 * (d0 + d1),
                6.0 * (p1 - p0) - 4.0 * d0 - 2.0 * d1,
                d0,
            ];
        }
        Segment {
            q,
            h,
            d,
            roots: Default::default(),
        }
    }

    /// `|dp/du|` at `u`.
    #[inline]
    fn speed(&self, u: f64) -> f64 {
        self.speed_and_turn(u).0
    }

    /// `|dp/du|` at `u`, and `dp/du · d²p/du²` there (the speed's slope times the speed).
    #[inline]
    fn speed_and_turn(&self, u: f64) -> (f64, f64) {
        let (mut vv, mut va) = (0.0, 0.0);
        for &[a, b, e] in &self.q[..self.d] {
            let (v, dv) = ((a * u + b) * u + e, 2.0 * a * u + b);
            vv += v * v;
            va += v * dv;
        }
        (vv.sqrt(), va)
    }

    /// The 8-point rule over [a, b] (three and four dimensions).
    fn rule(&self, a: f64, b: f64) -> f64 {
        let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
        let mut sum = 0.0;
        for (x, w) in planar::rule8().nodes() {
            sum += w * (self.speed(mid - half * x) + self.speed(mid + half * x));
        }
        sum * half
    }

    /// The length over [a, b], given the rule's value `whole` there: the halves' sum where
    /// it agrees with `whole` to `RELATIVE` of `scale`, else each half refined.
    fn refine(&self, a: f64, b: f64, whole: f64, scale: f64, depth: u32) -> f64 {
        let m = 0.5 * (a + b);
        let (left, right) = (self.rule(a, m), self.rule(m, b));
        let halves = left + right;
        if (halves - whole).abs() <= RELATIVE * scale || depth >= MAX_DEPTH {
            return halves;
        }
        self.refine(a, m, left, scale, depth + 1) + self.refine(m, b, right, scale, depth + 1)
    }

    /// The zeros inside (0, 1) of each coordinate of `dp/du` (a quadratic), in order:
    /// where `|dp/du|` can have a kink (in one dimension) or a cusp (every coordinate at
    /// once); cutting there keeps the refinement from stopping early near either.
    fn turns(&self) -> ([f64; 2 * MAX_DIM], usize) {
        let mut roots = [0.0; 2 * MAX_DIM];
        let mut n = 0;
        for &[a, b, e] in &self.q[..self.d] {
            let mut push = |u: f64| {
                if u > 0.0 && u < 1.0 {
                    roots[n] = u;
                    n += 1;
                }
            };
            if a.abs() > 1e-14 * (b.abs() + e.abs()) {
                let disc = b * b - 4.0 * a * e;
                if disc >= 0.0 {
                    // The root of larger magnitude first, then the other from the product.
                    let q = -0.5 * (b + b.signum() * disc.sqrt());
                    push(q / a);
                    if q != 0.0 {
                        push(e / q);
                    }
                }
            } else if b != 0.0 {
                push(-e / b);
            }
        }
        roots[..n].sort_by(f64::total_cmp);
        (roots, n)
    }

    /// The two coordinates' quadratics (two dimensions).
    fn planar(&self) -> planar::Quadratics {
        [self.q[0], self.q[1]]
    }

    /// The length over [0, u].
    fn length_to(&self, u: f64) -> f64 {
        self.between(0.0, u)
    }

    /// The length over [lo, hi] (`lo` ≤ `hi`).
    fn between(&self, lo: f64, hi: f64) -> f64 {
        if hi <= lo {
            return 0.0;
        }
        match self.d {
            1 => self.variation(hi) - self.variation(lo),
            2 if planar::finite(&self.roots) => planar::length(&self.planar(), &self.roots, lo, hi),
            _ => self.refined(lo, hi),
        }
    }

    /// In one dimension, the length over [0, u]: `|Δp|` between the turns, exactly.
    fn variation(&self, u: f64) -> f64 {
        let [a, b, e] = self.q[0];
        // p(t) - p(0), the integral of dp/du.
        let p = |t: f64| ((a / 3.0 * t + 0.5 * b) * t + e) * t;
        let (turns, n) = self.turns();
        let (mut prev, mut sum) = (0.0, 0.0);
        for &t in turns[..n].iter().filter(|&&t| t < u).chain([&u]) {
            let here = p(t);
            sum += (here - prev).abs();
            prev = here;
        }
        sum
    }

    /// In three and four dimensions (and in two where the roots overflow), the length over
    /// [lo, hi]: the rule refined on each piece between the turns.
    fn refined(&self, lo: f64, hi: f64) -> f64 {
        let whole = self.rule(lo, hi);
        // The scale is the piece's own rough length; a piece of no length needs no refining.
        if whole == 0.0 {
            return 0.0;
        }
        let (turns, n) = self.turns();
        let mut a = lo;
        let mut sum = 0.0;
        for &b in turns[..n]
            .iter()
            .filter(|&&t| t > lo && t < hi)
            .chain([&hi])
        {
            if b > a {
                let rough = if a == lo && b == hi {
                    whole
                } else {
                    self.rule(a, b)
                };
                sum += self.refine(a, b, rough, whole.abs(), 0);
                a = b;
            }
        }
        sum
    }
}

/// The lengths of every segment of splines `splines`, in order, into `out`.
fn measure(curves: &Curves, splines: std::ops::Range<usize>, out: &mut [f64]) {
    let mut gather = planar::Gather::default();
    let mut to = 0;
    for s in splines.clone() {
        for k in 0..curves.segments(s) {
            let seg = Segment::unsolved(curves, s, k);
            out[to] = 0.0;
            if seg.d == 2 {
                gather.segment(&seg.planar(), to, out);
            } else {
                out[to] = seg.length_to(1.0);
            }
            to += 1;
        }
    }
    for &to in gather.finish(out) {
        // Roots not finite (coefficients near overflow): found again and measured alone.
        let (mut s, mut k) = (splines.start, to);
        while k >= curves.segments(s) {
            k -= curves.segments(s);
            s += 1;
        }
        out[to] = Segment::unsolved(curves, s, k).refined(0.0, 1.0);
    }
}

/// Splines measured together by one task of [`Curves::lengths`].
const SPLINES_PER_TASK: usize = 256;

impl Curves {
    /// The arc length of spline `s`: `∫ |p'(x)| dx` from its first knot to its last (for a
    /// periodic spline the closed loop; in one dimension the total variation of `p`),
    /// accurate to about 1e-12 relative.
    pub fn length(&self, s: usize) -> f64 {
        self.segment_lengths(s).iter().sum()
    }

    /// The arc length of every spline, in order (in parallel).
    pub fn lengths(&self) -> Vec<f64> {
        let mut lengths = vec![0.0; self.len()];
        lengths
            .par_chunks_mut(SPLINES_PER_TASK)
            .enumerate()
            .for_each_init(Vec::new, |segments, (task, lengths)| {
                let first = task * SPLINES_PER_TASK;
                let splines = first..first + lengths.len();
                segments.resize(splines.clone().map(|s| self.segments(s)).sum(), 0.0);
                measure(self, splines.clone(), segments);
                let mut rest = &segments[..];
                for (length, s) in lengths.iter_mut().zip(splines) {
                    let (these, after) = rest.split_at(self.segments(s));
                    *length = these.iter().sum();
                    rest = after;
                }
            });
        lengths
    }

    /// The lengths of the segments of spline `s`, in order.
    pub fn segment_lengths(&self, s: usize) -> Vec<f64> {
        let mut out = vec![0.0; self.segments(s)];
        measure(self, s..s + 1, &mut out);
        out
    }

    /// The knot parameter at arc length `length` along spline `s` from its first knot:
    /// lengths below 0 or beyond the spline's give its first or last knot, except on a
    /// periodic spline, which wraps around its loop. NaN gives NaN.
    pub fn parameter_at_length(&self, s: usize, length: f64) -> f64 {
        self.parameter_at_length_in(s, length, &self.segment_lengths(s))
    }

    /// [`Curves::parameter_at_length`] with the spline's [`Curves::segment_lengths`] already
    /// computed (the work of placing many lengths along one spline).
    pub fn parameter_at_length_in(&self, s: usize, length: f64, segments: &[f64]) -> f64 {
        self.parameter_walked(&mut Walk::new(self, s, segments), length)
    }

    /// [`Curves::parameter_at_length`] at each of `lengths` along spline `s`, given its
    /// [`Curves::segment_lengths`]: where the lengths ascend (as samples spaced along a
    /// curve do), each is found from the one before, measuring only the way between.
    pub fn parameters_at_lengths(&self, s: usize, lengths: &[f64], segments: &[f64]) -> Vec<f64> {
        let mut walk = Walk::new(self, s, segments);
        lengths
            .iter()
            .map(|&l| self.parameter_walked(&mut walk, l))
            .collect()
    }

    fn parameter_walked(&self, walk: &mut Walk, length: f64) -> f64 {
        let (s, segments, total) = (walk.s, walk.segments, walk.total);
        let x = self.knots(s);
        let (first, last) = (x[0], x[x.len() - 1]);
        if length.is_nan() {
            return f64::NAN;
        }
        let mut rest = if self.is_closed(s) && total > 0.0 && !(0.0..=total).contains(&length) {
            length.rem_euclid(total)
        } else {
            length
        };
        if rest <= 0.0 || total == 0.0 {
            return first;
        }
        if rest >= total {
            return last;
        }
        // The segment, from the one walked where the length is beyond its start.
        let (mut k, mut start) = if rest >= walk.start {
            (walk.k, walk.start)
        } else {
            (0, 0.0)
        };
        rest -= start;
        while k + 1 < segments.len() && rest > segments[k] {
            rest -= segments[k];
            start += segments[k];
            k += 1;
        }
        let rest = rest.min(segments[k]);
        let u = walk.to(k, start, rest);
        if u >= 1.0 {
            x[k + 1]
        } else {
            x[k] + u * walk.seg.h
        }
    }
}

/// The `u` in [from, 1] where the segment's length from 0 is `target` (of `total`), given
/// `before`, its length up to `from`, and that length at `u`: steps of Newton's kind from
/// `from`, kept inside a bracket that bisection narrows where a step leaves it, each step's
/// length measured from the last (so that the steps after the first measure little).
fn invert(seg: &Segment, (from, before): (f64, f64), target: f64, total: f64) -> (f64, f64) {
    if target <= before || total <= 0.0 {
        return (from, before);
    }
    let (mut u, mut length) = (from, before);
    let (mut lo, mut hi) = (from, 1.0_f64);
    for _ in 0..100 {
        let f = length - target;
        if f.abs() <= 1e-14 * total {
            break;
        }
        if f < 0.0 {
            lo = u;
        } else {
            hi = u;
        }
        // Newton's step, with the speed's slope taken in (Halley's: the error then falls
        // with its cube, and a sample spaced from the last is found in two measures).
        let (speed, turn) = seg.speed_and_turn(u);
        let inv = 1.0 / speed;
        let newton = -f * inv;
        let step = u + newton - 0.5 * turn * (newton * inv) * (newton * inv);
        let next = if speed > 0.0 && step > lo && step < hi {
            step
        } else {
            0.5 * (lo + hi)
        };
        length = if next > u {
            length + seg.between(u, next)
        } else {
            length - seg.between(next, u)
        };
        u = next;
        if hi - lo <= 4.0 * f64::EPSILON {
            break;
        }
    }
    (u, length)
}

/// The parameters at ascending lengths along one spline, each found from the one before:
/// within a segment, a length is measured from the last parameter found, not from the
/// segment's start (the work of `--spacing`, whose steps are short).
struct Walk<'a> {
    curves: &'a Curves,
    s: usize,
    segments: &'a [f64],
    /// The segment walked, its length's start along the spline, the last parameter found
    /// in it and the length from the segment's start to there.
    k: usize,
    start: f64,
    seg: Segment,
    at: (f64, f64),
    /// The spline's length.
    total: f64,
}

impl<'a> Walk<'a> {
    fn new(curves: &'a Curves, s: usize, segments: &'a [f64]) -> Walk<'a> {
        Walk {
            curves,
            s,
            segments,
            k: 0,
            start: 0.0,
            seg: Segment::new(curves, s, 0),
            at: (0.0, 0.0),
            total: segments.iter().sum(),
        }
    }

    /// The `u` of segment `self.k` at length `rest` from the segment's start, `rest` at
    /// least the last one's.
    fn to(&mut self, k: usize, start: f64, rest: f64) -> f64 {
        if k != self.k || rest < self.at.1 {
            if k != self.k {
                self.seg = Segment::new(self.curves, self.s, k);
            }
            (self.k, self.start, self.at) = (k, start, (0.0, 0.0));
        }
        self.at = invert(&self.seg, self.at, rest, self.segments[k]);
        self.at.0
    }
}

#[cfg(test)]
mod tests {
    use crate::{Batch, End, Knots};

    fn line() -> crate::Curves {
        let mut b = Batch::new(2).unwrap();
        b.push(
            &[0.0, 0.0, 3.0, 4.0, 6.0, 8.0],
            End::Natural,
            &Knots::Uniform,
        )
        .unwrap();
        crate::solve(b)
    }

    #[test]
    fn a_straight_line_has_its_chord_length() {
        let c = line();
        assert!((c.length(0) - 10.0).abs() < 1e-12);
        assert_eq!(c.lengths().len(), 1);
    }

    /// The same curves in one, two and three dimensions (the others zero) take the three
    /// ways of measuring: exact variation, the roots' rules, refined halving. They agree
    /// to 1e-12, on splines with cusps (a point repeated), turns and loops.
    #[test]
    fn every_dimension_measures_the_same_curve_alike() {
        let mut rng = crate::testing::random::Rng::new(7);
        let ends = [End::Natural, End::NotAKnot, End::Periodic, End::CatmullRom];
        let knots = [Knots::Uniform, Knots::Chordal, Knots::Centripetal];
        let (mut one, mut two, mut three) = (
            Batch::new(1).unwrap(),
            Batch::new(2).unwrap(),
            Batch::new(3).unwrap(),
        );
        for i in 0..600 {
            let n = 3 + i % 10;
            let mut xy: Vec<[f64; 2]> = (0..n)
                .map(|_| [rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0)])
                .collect();
            let (end, mut knots) = (&ends[i % 4], &knots[(i / 4) % 3]);
            if i % 5 == 0 {
                // A repeated point (uniform knots): the curve stops there, a cusp.
                xy[n / 2] = xy[n / 2 - 1];
                knots = &Knots::Uniform;
            }
            let flat2: Vec<f64> = xy.iter().flatten().copied().collect();
            let flat3: Vec<f64> = xy.iter().flat_map(|p| [p[0], p[1], 0.0]).collect();
            two.push(&flat2, end.clone(), knots).unwrap();
            three.push(&flat3, end.clone(), knots).unwrap();
            // In one dimension the x coordinate alone, against (x, 0) in two.
            let x: Vec<f64> = xy.iter().map(|p| p[0]).collect();
            let x0: Vec<f64> = xy.iter().flat_map(|p| [p[0], 0.0]).collect();
            one.push(&x, end.clone(), &Knots::Uniform).unwrap();
            two.push(&x0, end.clone(), &Knots::Uniform).unwrap();
        }
        let (one, two, three) = (crate::solve(one), crate::solve(two), crate::solve(three));
        let (l1, l2, l3) = (one.lengths(), two.lengths(), three.lengths());
        for i in 0..600 {
            let (planar, flat, line) = (l2[2 * i], l3[i], l2[2 * i + 1]);
            assert!(
                (planar - flat).abs() <= 1e-12 * flat,
                "{i}: {planar} vs {flat} in 3-D"
            );
            assert!(
                (line - l1[i]).abs() <= 1e-12 * l1[i],
                "{i}: {line} vs {} in 1-D",
                l1[i]
            );
        }
    }

    #[test]
    fn parameter_at_length_inverts_length() {
        let mut b = Batch::new(2).unwrap();
        b.push(
            &[0.0, 0.0, 1.0, 2.0, 3.0, 3.0, 6.0, 3.0, 8.0, 0.0],
            End::Natural,
            &Knots::Chordal,
        )
        .unwrap();
        let c = crate::solve(b);
        let total = c.length(0);
        let x = c.knots(0).to_vec();
        for j in 0..=20 {
            let s = total * j as f64 / 20.0;
            let t = c.parameter_at_length(0, s);
            assert!(t >= x[0] && t <= x[x.len() - 1]);
            // The length up to t, from a copy of the curves cut at t, is s.
            let k = crate::sampling::segment_of(&x, t);
            let seg = super::Segment::new(&c, 0, k);
            let before: f64 = c.segment_lengths(0)[..k].iter().sum();
            let got = before + seg.length_to((t - x[k]) / seg.h);
            assert!((got - s).abs() <= 1e-12 * total, "{j}: {got} vs {s}");
        }
        assert_eq!(c.parameter_at_length(0, -1.0), x[0]);
        assert_eq!(c.parameter_at_length(0, 2.0 * total), x[x.len() - 1]);
        assert!(c.parameter_at_length(0, f64::NAN).is_nan());
    }

    /// Walking ascending lengths (and some going back, and past either end) along curves
    /// in one, two and three dimensions, open and closed, lands where each length alone
    /// lands, to 1e-12 of the spline's length.
    #[test]
    fn walked_lengths_land_where_each_alone_lands() {
        let xy = [0.0, 0.0, 1.0, 2.0, 3.0, 3.0, 6.0, 3.0, 8.0, 0.0, 7.0, -2.0];
        for (dim, end) in [
            (1, End::Natural),
            (2, End::Natural),
            (2, End::Periodic),
            (3, End::NotAKnot),
        ] {
            let mut b = Batch::new(dim).unwrap();
            let points: Vec<f64> = xy
                .chunks(2)
                .flat_map(|p| [p[0], p[1], p[0] * p[1] / 8.0][..dim].to_vec())
                .collect();
            b.push(&points, end.clone(), &Knots::Uniform).unwrap();
            let c = crate::solve(b);
            let (segments, total) = (c.segment_lengths(0), c.length(0));
            let mut lengths: Vec<f64> = (0..=200).map(|j| total * j as f64 / 200.0).collect();
            lengths.extend([0.3 * total, 0.1 * total, -1.0, 1.7 * total, 0.9 * total]);
            let walked = c.parameters_at_lengths(0, &lengths, &segments);
            for (&l, &t) in lengths.iter().zip(&walked) {
                let alone = c.parameter_at_length_in(0, l, &segments);
                let along = |t: f64| {
                    let x = c.knots(0);
                    let k = crate::sampling::segment_of(x, t);
                    let seg = super::Segment::new(&c, 0, k);
                    segments[..k].iter().sum::<f64>() + seg.length_to((t - x[k]) / seg.h)
                };
                let (a, b) = (along(t), along(alone));
                assert!(
                    (a - b).abs() <= 1e-12 * total,
                    "{dim}-D {end:?} at {l}: {a} vs {b}"
                );
            }
        }
    }
}
