//! Arc length: `∫ |p'(x)| dx` over each spline's knots (a periodic spline's closed loop),
//! in f64, by Gauss–Legendre quadrature on every segment (split where a coordinate of p'
//! changes sign), halved where the halves disagree
//! with the whole by more than 1e-12 relative; and its inverse, the knot parameter at a
//! given length.

use rayon::prelude::*;

use crate::batch::MAX_DIM;
use crate::curves::Curves;

/// Relative accuracy each segment's length is refined to.
const RELATIVE: f64 = 1e-12;
/// Halvings at most (a segment is then cut in 2^30 pieces where it needs it).
const MAX_DEPTH: u32 = 30;

/// The 8-point Gauss–Legendre rule on [-1, 1]: nodes ±x, weights w (exact for degree 15).
const GL_X: [f64; 4] = [
    0.183_434_642_495_649_8,
    0.525_532_409_916_329,
    0.796_666_477_413_626_7,
    0.960_289_856_497_536_3,
];
const GL_W: [f64; 4] = [
    0.362_683_783_378_362,
    0.313_706_645_877_887_3,
    0.222_381_034_453_374_5,
    0.101_228_536_290_376_3,
];

/// One segment in its own parameter `u` in [0, 1]: `p(u) = H0 p0 + H1 d0 + H2 d1 + H3 p1`
/// per coordinate, slopes scaled by the knot gap, so that `|dp/du| du = |p'(x)| dx`; kept
/// as the coefficients of `dp/du = a u² + b u + e` (the Hermite bases' derivatives
/// gathered), one `[a, b, e]` per coordinate.
struct Segment {
    q: [[f64; 3]; MAX_DIM],
    h: f64,
    d: usize,
}

impl Segment {
    fn new(curves: &Curves, s: usize, k: usize) -> Segment {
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
        Segment { q, h, d }
    }

    /// `|dp/du|` at `u`.
    #[inline]
    fn speed(&self, u: f64) -> f64 {
        let mut sum = 0.0;
        for &[a, b, e] in &self.q[..self.d] {
            let v = (a * u + b) * u + e;
            sum += v * v;
        }
        sum.sqrt()
    }

    /// The 8-point rule over [a, b].
    fn rule(&self, a: f64, b: f64) -> f64 {
        let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
        let mut sum = 0.0;
        for (x, w) in GL_X.iter().zip(GL_W) {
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

    /// The length over [0, u]: the rule refined on each piece between the turns.
    fn length_to(&self, u: f64) -> f64 {
        if u <= 0.0 {
            return 0.0;
        }
        let whole = self.rule(0.0, u);
        // The scale is the piece's own rough length; a piece of no length needs no refining.
        if whole == 0.0 {
            return 0.0;
        }
        let (turns, n) = self.turns();
        let mut a = 0.0;
        let mut sum = 0.0;
        for &b in turns[..n].iter().filter(|&&t| t < u).chain([&u]) {
            if b > a {
                let rough = if a == 0.0 && b == u {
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

/// Length of segment `k` of spline `s`.
fn segment_length(curves: &Curves, s: usize, k: usize) -> f64 {
    Segment::new(curves, s, k).length_to(1.0)
}

impl Curves {
    /// The arc length of spline `s`: `∫ |p'(x)| dx` from its first knot to its last (for a
    /// periodic spline the closed loop; in one dimension the total variation of `p`),
    /// accurate to about 1e-12 relative.
    pub fn length(&self, s: usize) -> f64 {
        (0..self.segments(s))
            .map(|k| segment_length(self, s, k))
            .sum()
    }

    /// The arc length of every spline, in order (in parallel).
    pub fn lengths(&self) -> Vec<f64> {
        (0..self.len())
            .into_par_iter()
            .with_min_len(64)
            .map(|s| self.length(s))
            .collect()
    }

    /// The lengths of the segments of spline `s`, in order.
    pub fn segment_lengths(&self, s: usize) -> Vec<f64> {
        (0..self.segments(s))
            .map(|k| segment_length(self, s, k))
            .collect()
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
        let x = self.knots(s);
        let (first, last) = (x[0], x[x.len() - 1]);
        let total: f64 = segments.iter().sum();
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
        let mut k = 0;
        while k + 1 < segments.len() && rest > segments[k] {
            rest -= segments[k];
            k += 1;
        }
        let rest = rest.min(segments[k]);
        let seg = Segment::new(self, s, k);
        let u = invert(&seg, rest, segments[k]);
        if u >= 1.0 { x[k + 1] } else { x[k] + u * seg.h }
    }
}

/// The `u` in [0, 1] where the segment's length from 0 is `target` (of `total`): Newton's
/// steps kept inside a bracket that bisection narrows where a step leaves it.
fn invert(seg: &Segment, target: f64, total: f64) -> f64 {
    if target <= 0.0 || total <= 0.0 {
        return 0.0;
    }
    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
    let mut u = target / total;
    for _ in 0..100 {
        let f = seg.length_to(u) - target;
        if f.abs() <= 1e-14 * total {
            return u;
        }
        if f < 0.0 {
            lo = u;
        } else {
            hi = u;
        }
        let speed = seg.speed(u);
        let next = u - f / speed;
        u = if speed > 0.0 && next > lo && next < hi {
            next
        } else {
            0.5 * (lo + hi)
        };
        if hi - lo <= 4.0 * f64::EPSILON {
            return u;
        }
    }
    u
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
}
