//! Arc length: `∫ |p'(x)| dx` over each spline's knots (a periodic spline's closed loop),
//! in f64, and its inverse, the knot parameter at a given length. Each segment is
//! measured in its own parameter `u` in [0, 1], where `dp/du` is a quadratic per coordinate:
//!
//! - in one dimension the length is the total variation of `p`, exact: `|Δp|` summed
//!   between the zeros of `dp/du`;
//! - in two, `dp/du` read as the complex number `x' + i y'` is a complex quadratic, so the
//!   speed is `|a| |u − z1| |u − z2|` with its two roots `z1`, `z2`. The speed is analytic
//!   but at those roots and their conjugates, and the error of the `n`-point Gauss–Legendre
//!   rule on a piece is below `0.2 (4 / n)^1.5 ρ^-2n` of the piece's length, `ρ` the
//!   largest Bernstein ellipse around the piece that leaves the roots outside (the bound
//!   holds on every segment of the benchmark batch). Each piece takes the fewest nodes that
//!   bring that bound under 1e-13, and a piece too near a root for 32 nodes is cut at the
//!   root's real part, or a quarter in from the end nearer it: no trial evaluations;
//! - in three and four, the 8-point rule on the pieces between the zeros of each
//!   coordinate of `dp/du`, halved where the halves disagree with the whole by more than
//!   1e-14 relative (looser, the halving can stop early beside a near-cusp).

use rayon::prelude::*;

use crate::batch::MAX_DIM;
use crate::curves::Curves;

/// Agreement of halves with their whole that ends the halving in three and four dimensions.
const RELATIVE: f64 = 1e-14;
/// Halvings at most (a segment is then cut in 2^30 pieces where it needs it).
const MAX_DEPTH: u32 = 30;
/// Cuts at most toward a root in two dimensions (a root closer than 2^-40 of the segment
/// to it is as good as on it: the speed there is as good as linear).
const MAX_CUTS: u32 = 40;

/// A Gauss–Legendre rule on [-1, 1]: its nodes ±x and their weights, the positive half.
type Rule<const H: usize> = ([f64; H], [f64; H]);

const GL4: Rule<2> = (
    [0.33998104358485626, 0.8611363115940526],
    [0.6521451548625464, 0.34785484513745357],
);
const GL6: Rule<3> = (
    [0.2386191860831969, 0.6612093864662645, 0.9324695142031519],
    [0.46791393457269104, 0.3607615730481387, 0.17132449237917027],
);
const GL8: Rule<4> = (
    [
        0.18343464249564978,
        0.525532409916329,
        0.7966664774136267,
        0.9602898564975362,
    ],
    [
        0.36268378337836166,
        0.3137066458778869,
        0.22238103445337443,
        0.10122853629037706,
    ],
);
const GL10: Rule<5> = (
    [
        0.14887433898163122,
        0.4333953941292472,
        0.6794095682990244,
        0.8650633666889845,
        0.9739065285171717,
    ],
    [
        0.2955242247147528,
        0.2692667193099965,
        0.219086362515982,
        0.1494513491505804,
        0.06667134430868814,
    ],
);
const GL12: Rule<6> = (
    [
        0.1252334085114689,
        0.3678314989981802,
        0.5873179542866175,
        0.7699026741943047,
        0.9041172563704748,
        0.9815606342467192,
    ],
    [
        0.2491470458134027,
        0.2334925365383546,
        0.20316742672306573,
        0.16007832854334642,
        0.10693932599531907,
        0.04717533638651141,
    ],
);
const GL16: Rule<8> = (
    [
        0.09501250983763744,
        0.2816035507792589,
        0.45801677765722737,
        0.6178762444026438,
        0.755404408355003,
        0.8656312023878318,
        0.9445750230732326,
        0.9894009349916499,
    ],
    [
        0.18945061045506864,
        0.18260341504492364,
        0.16915651939500265,
        0.1495959888165767,
        0.12462897125553407,
        0.0951585116824926,
        0.062253523938647456,
        0.027152459411754176,
    ],
);
const GL20: Rule<10> = (
    [
        0.07652652113349734,
        0.22778585114164507,
        0.37370608871541955,
        0.5108670019508271,
        0.636053680726515,
        0.7463319064601508,
        0.8391169718222188,
        0.912234428251326,
        0.9639719272779138,
        0.993128599185095,
    ],
    [
        0.15275338713072628,
        0.14917298647260424,
        0.1420961093183824,
        0.1316886384491769,
        0.1181945319615186,
        0.1019301198172407,
        0.08327674157670471,
        0.06267204833410879,
        0.040601429800386446,
        0.017614007139150893,
    ],
);
const GL24: Rule<12> = (
    [
        0.06405689286260563,
        0.1911188674736163,
        0.3150426796961634,
        0.4337935076260451,
        0.5454214713888396,
        0.6480936519369755,
        0.7401241915785544,
        0.820001985973903,
        0.8864155270044011,
        0.9382745520027328,
        0.9747285559713095,
        0.9951872199970213,
    ],
    [
        0.12793819534675202,
        0.12583745634682825,
        0.1216704729278033,
        0.11550566805372552,
        0.10744427011596556,
        0.09761865210411393,
        0.0861901615319532,
        0.07334648141108016,
        0.05929858491543636,
        0.04427743881741941,
        0.02853138862893356,
        0.01234122979998869,
    ],
);
const GL32: Rule<16> = (
    [
        0.048307665687738324,
        0.1444719615827965,
        0.23928736225213706,
        0.33186860228212767,
        0.42135127613063533,
        0.5068999089322294,
        0.5877157572407623,
        0.6630442669302152,
        0.7321821187402897,
        0.7944837959679424,
        0.84936761373257,
        0.8963211557660521,
        0.9349060759377397,
        0.9647622555875064,
        0.9856115115452684,
        0.9972638618494816,
    ],
    [
        0.09654008851472766,
        0.09563872007927471,
        0.09384439908080451,
        0.09117387869576378,
        0.08765209300440378,
        0.08331192422694671,
        0.07819389578707023,
        0.07234579410884834,
        0.06582222277636168,
        0.058684093478535565,
        0.05099805926237609,
        0.042835898022226836,
        0.034273862913021765,
        0.025392065309262024,
        0.016274394730905743,
        0.007018610009470506,
    ],
);

/// The node counts of the rules, fewest first.
const ORDERS: [usize; 9] = [4, 6, 8, 10, 12, 16, 20, 24, 32];

/// For each rule of `ORDERS`, the `ρ` at which `0.2 (4 / n)^1.5 ρ^-2n` is 1e-13.
const RHO: [f64; 9] = [
    34.48488241248216,
    10.071042427814312,
    5.502915101886499,
    3.84774248941456,
    3.0389449856145,
    2.270835240303935,
    1.911236253259196,
    1.705902602168988,
    1.482645835671544,
];

/// For each `ρ` of `RHO`, its ellipse `x²/α² + y²/β² = 1` (foci ±1) as `(1/α², 1/β²)`.
const ELLIPSES: [(f64, f64); 9] = {
    let mut e = [(0.0, 0.0); 9];
    let mut i = 0;
    while i < 9 {
        let (r, inv) = (RHO[i], 1.0 / RHO[i]);
        let (a, b) = (0.5 * (r + inv), 0.5 * (r - inv));
        e[i] = (1.0 / (a * a), 1.0 / (b * b));
        i += 1;
    }
    e
};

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

    /// The 8-point rule over [a, b] (three and four dimensions).
    fn rule(&self, a: f64, b: f64) -> f64 {
        let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
        let mut sum = 0.0;
        for (x, w) in GL8.0.iter().zip(GL8.1) {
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

    /// The length over [0, u].
    fn length_to(&self, u: f64) -> f64 {
        if u <= 0.0 {
            return 0.0;
        }
        match self.d {
            1 => self.variation(u),
            2 => {
                let (roots, n) = self.roots();
                let roots = &roots[..n];
                if roots
                    .iter()
                    .all(|&(re, im)| re.is_finite() && im.is_finite())
                {
                    self.guided(roots, 0.0, u, 0)
                } else {
                    self.refined(u)
                }
            }
            _ => self.refined(u),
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

    /// In two dimensions, the roots in `u` of `x' + i y'` (a complex quadratic) as
    /// `(re, im)`: none where the speed is constant.
    fn roots(&self) -> ([(f64, f64); 2], usize) {
        let none = [(0.0, 0.0); 2];
        // The roots do not change with scale: coefficients of magnitude 1 keep their
        // squares from overflowing or underflowing.
        let scale = self.q[0]
            .iter()
            .chain(&self.q[1])
            .fold(0.0, |m: f64, c| m.max(c.abs()));
        if scale == 0.0 || !scale.is_finite() {
            return (none, 0);
        }
        let inv = 1.0 / scale;
        let [[ax, bx, ex], [ay, by, ey]] = if inv.is_finite() {
            [0, 1].map(|k| self.q[k].map(|c| c * inv))
        } else {
            [0, 1].map(|k| self.q[k].map(|c| c / scale))
        };
        if ax.abs() + ay.abs() <= 1e-14 * (bx.abs() + by.abs() + ex.abs() + ey.abs()) {
            // A linear x' + i y': one root, -e / b.
            let bb = bx * bx + by * by;
            if bb == 0.0 {
                return (none, 0);
            }
            return (
                [
                    (-(ex * bx + ey * by) / bb, (ex * by - ey * bx) / bb),
                    (0.0, 0.0),
                ],
                1,
            );
        }
        // b² - 4ae and its square root, on the side that adds to b without cancelling.
        let (dx, dy) = (
            bx * bx - by * by - 4.0 * (ax * ex - ay * ey),
            2.0 * bx * by - 4.0 * (ax * ey + ay * ex),
        );
        let m = (dx * dx + dy * dy).sqrt();
        let (mut sx, mut sy) = ((0.5 * (m + dx)).sqrt(), (0.5 * (m - dx)).sqrt());
        if dy < 0.0 {
            sy = -sy;
        }
        if bx * sx + by * sy < 0.0 {
            (sx, sy) = (-sx, -sy);
        }
        let (qx, qy) = (-0.5 * (bx + sx), -0.5 * (by + sy));
        let div = |(nx, ny): (f64, f64), (dx, dy): (f64, f64)| {
            let r = 1.0 / (dx * dx + dy * dy);
            ((nx * dx + ny * dy) * r, (ny * dx - nx * dy) * r)
        };
        if qx == 0.0 && qy == 0.0 {
            // b = 0 and ae = 0, with a ≠ 0: e = 0, a double root at 0.
            return ([(0.0, 0.0); 2], 2);
        }
        ([div((qx, qy), (ax, ay)), div((ex, ey), (qx, qy))], 2)
    }

    /// In two dimensions, the length over [lo, hi], given the roots of `x' + i y'`: the
    /// rule of fewest nodes whose bound (see the module's doc) is met, or the piece cut.
    fn guided(&self, roots: &[(f64, f64)], lo: f64, hi: f64, cuts: u32) -> f64 {
        let (mid, half) = (0.5 * (lo + hi), 0.5 * (hi - lo));
        let inv = 1.0 / half;
        // The rule each root allows, and the real part of the root that allows the least.
        let (mut rule, mut nearest) = (0, mid);
        for &(re, im) in roots {
            let (x, y) = ((re - mid) * inv, im * inv);
            // A root on the real line at or beyond an end leaves the speed linear through
            // it: |u - z| is u - z or z - u over the whole piece.
            if y.abs() <= 1e-8 && x.abs() >= 1.0 - 1e-9 {
                continue;
            }
            let (x2, y2) = (x * x, y * y);
            let mut i = 0;
            while i < ELLIPSES.len() && x2 * ELLIPSES[i].0 + y2 * ELLIPSES[i].1 < 1.0 {
                i += 1;
            }
            if i > rule {
                (rule, nearest) = (i, re);
            }
        }
        if rule < ORDERS.len() || cuts >= MAX_CUTS {
            return half * self.gauss(mid, half, rule.min(ORDERS.len() - 1));
        }
        let width = hi - lo;
        let cut = if nearest > lo + width / 16.0 && nearest < hi - width / 16.0 {
            nearest
        } else if nearest <= mid {
            lo + width / 4.0
        } else {
            hi - width / 4.0
        };
        self.guided(roots, lo, cut, cuts + 1) + self.guided(roots, cut, hi, cuts + 1)
    }

    /// In two dimensions, rule `i` of `ORDERS` over [mid - half, mid + half], on [-1, 1].
    fn gauss(&self, mid: f64, half: f64, i: usize) -> f64 {
        // dp/du at mid + half v, as c0 + c1 v + c2 v² per coordinate.
        let c = [0, 1].map(|k| {
            let [a, b, e] = self.q[k];
            [
                (a * mid + b) * mid + e,
                (2.0 * a * mid + b) * half,
                a * half * half,
            ]
        });
        match i {
            0 => pairs(&c, &GL4),
            1 => pairs(&c, &GL6),
            2 => pairs(&c, &GL8),
            3 => pairs(&c, &GL10),
            4 => pairs(&c, &GL12),
            5 => pairs(&c, &GL16),
            6 => pairs(&c, &GL20),
            7 => pairs(&c, &GL24),
            _ => pairs(&c, &GL32),
        }
    }

    /// In three and four dimensions, the length over [0, u]: the rule refined on each
    /// piece between the turns.
    fn refined(&self, u: f64) -> f64 {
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

/// A rule over [-1, 1] of the speed `|c0 + c1 v + c2 v²|` (two coordinates), its nodes
/// taken in pairs ±x that share `c0 + c2 x²`.
#[inline(always)]
fn pairs<const H: usize>(c: &[[f64; 3]; 2], (x, w): &Rule<H>) -> f64 {
    let mut sum = 0.0;
    for j in 0..H {
        let (mut plus, mut minus) = (0.0, 0.0);
        for &[c0, c1, c2] in c {
            let (even, odd) = (c0 + c2 * x[j] * x[j], c1 * x[j]);
            plus += (even + odd) * (even + odd);
            minus += (even - odd) * (even - odd);
        }
        sum += w[j] * (plus.sqrt() + minus.sqrt());
    }
    sum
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
}
