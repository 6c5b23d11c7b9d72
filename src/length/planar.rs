//! Arc length in two dimensions. A segment's `dp/du` read as the complex number
//! `x' + i y'` is a complex quadratic, so the speed is `|a| |u − z1| |u − z2|` with its two
//! roots `z1`, `z2`. The speed is analytic but at those roots and their conjugates, and the
//! error of the `n`-point Gauss–Legendre rule on a piece is below `0.2 (4 / n)^1.5 ρ^-2n` of
//! the piece's length, `ρ` the largest Bernstein ellipse around the piece that leaves the
//! roots outside (an empirical constant: `the_bound_holds_on_the_benchmark_pieces` finds
//! every piece of 30 000 segments of the benchmark batch within it, the worst at 0.65 of
//! it). Each piece takes the fewest nodes of 4, 6, …,
//! 32 that bring that bound under [`TARGET`], and a piece too near a root for 32 nodes is cut
//! at the root's real part, or a little in from the end nearer it: no trial evaluations.
//!
//! [`plan`] makes one segment's pieces and [`piece`] evaluates one (the path of a length
//! to a parameter). For many segments, [`Gather`] finds their roots four at a time in SIMD
//! lanes ([`roots4`]), plans them all a round of cuts at a time (what four pieces need at
//! once, [`need4`], before any branch on it), and evaluates the pieces grouped by rule, side
//! by side (with AVX2 where the CPU has it): per piece, the same arithmetic as [`piece`].

use std::sync::LazyLock;

use wide::f64x4;

/// The bound each piece is held under, relative to its length.
const TARGET: f64 = 1e-12;
/// Rules of 4, 6, …, 32 nodes.
const RULES: usize = 15;
/// Node pairs ±x of the largest rule.
const MAX_PAIRS: usize = 16;
/// Cuts at most toward a root (a root closer than 2^-40 of the segment to it is as good as
/// on it: the speed there is as good as linear).
const MAX_CUTS: u32 = 40;
/// Where a cut falls, as a fraction of the piece in from its end, when the nearest root's
/// real part lies outside the piece's middle.
const IN_FROM_END: f64 = 0.15;
/// Pieces gathered before they are evaluated.
const GATHER: usize = 2048;

/// A Gauss–Legendre rule on [-1, 1] of `2 pairs` nodes ±x, with the `α²` of the ellipse
/// `x²/α² + y²/(α² − 1) = 1` (foci ±1) of the `ρ` that its bound needs.
pub(super) struct Rule {
    pairs: usize,
    x: [f64; MAX_PAIRS],
    w: [f64; MAX_PAIRS],
    a2: f64,
}

/// The rules, fewest nodes first, and the `α²` of each one's ellipse, side by side.
struct Table {
    rules: [Rule; RULES],
    a2: [f64; RULES],
}

static TABLE: LazyLock<Table> = LazyLock::new(|| {
    let rules: [Rule; RULES] = std::array::from_fn(|i| Rule::new(2 * i + 4));
    Table {
        a2: rules.each_ref().map(|r| r.a2),
        rules,
    }
});

/// The 8-point rule (for three and four dimensions).
pub(super) fn rule8() -> &'static Rule {
    &TABLE.rules[2]
}

impl Rule {
    fn new(n: usize) -> Rule {
        let (mut x, mut w) = ([0.0; MAX_PAIRS], [0.0; MAX_PAIRS]);
        for i in 0..n / 2 {
            // Newton's method on P_n from Tricomi's first guess, then P_n' at the node.
            let mut z = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            for _ in 0..8 {
                let (p, dp) = legendre(n, z);
                z -= p / dp;
            }
            let (_, dp) = legendre(n, z);
            (x[i], w[i]) = (z, 2.0 / ((1.0 - z * z) * dp * dp));
        }
        let rho = (0.2 * (4.0 / n as f64).powf(1.5) / TARGET).powf(0.5 / n as f64);
        let a = 0.5 * (rho + 1.0 / rho);
        Rule {
            pairs: n / 2,
            x,
            w,
            a2: a * a,
        }
    }

    /// The nodes and weights of the positive half.
    pub(super) fn nodes(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.x[..self.pairs].iter().copied().zip(self.w)
    }
}

/// `P_n(z)` and `P_n'(z)`, by the three-term recurrence.
fn legendre(n: usize, z: f64) -> (f64, f64) {
    let (mut p0, mut p1) = (1.0, z);
    for k in 2..=n {
        let k = k as f64;
        (p0, p1) = (p1, ((2.0 * k - 1.0) * z * p1 - (k - 1.0) * p0) / k);
    }
    (p1, n as f64 * (z * p1 - p0) / (z * z - 1.0))
}

/// `dp/du = a u² + b u + e` per coordinate, as `[a, b, e]`.
pub(super) type Quadratics = [[f64; 3]; 2];

/// Two roots, an absent one as [`NONE`].
pub(super) type Roots = [(f64, f64); 2];

/// An absent root: so far off the real line that the ellipse through it, on any piece, is
/// infinite, and it asks for nothing.
const NONE: (f64, f64) = (0.0, 1e300);

/// The roots in `u` of `x' + i y'` (a complex quadratic) as `(re, im)`: none where the
/// speed is constant.
pub(super) fn roots(q: &Quadratics) -> Roots {
    general_one(q).unwrap_or_else(|| special(q))
}

/// [`general`] of one segment: its roots where its case is the general one.
fn general_one(q: &Quadratics) -> Option<Roots> {
    let (found, general) = general(q.map(|q| q.map(f64x4::splat)));
    (general.to_bitmask() & 1 != 0)
        .then(|| found.map(|(re, im)| (re.to_array()[0], im.to_array()[0])))
}

/// [`roots`] of four segments at once.
#[inline(always)]
fn roots4(q: [&Quadratics; 4]) -> [Roots; 4] {
    let lanes: Lanes<f64x4> =
        std::array::from_fn(|i| std::array::from_fn(|k| f64x4::from(q.map(|q| q[i][k]))));
    let (found, general) = general(lanes);
    let (general, found) = (
        general.to_bitmask(),
        found.map(|(re, im)| (re.to_array(), im.to_array())),
    );
    std::array::from_fn(|l| {
        if general & (1 << l) != 0 {
            found.map(|(re, im)| (re[l], im[l]))
        } else {
            special(q[l])
        }
    })
}

/// The quadratics' coefficients, each a value or four side by side.
type Lanes<T> = [[T; 3]; 2];

/// The general case of [`roots`], without branches, four lanes at once; the mask is set in
/// the lanes where the case is the general one (coefficients of a finite, positive scale
/// that has a finite inverse; `x' + i y'` of degree two; `b² − 4ae` not cancelling `b`).
#[inline(always)]
fn general(q: Lanes<f64x4>) -> ([(f64x4, f64x4); 2], f64x4) {
    let zero = f64x4::splat(0.0);
    // The roots do not change with scale: coefficients of magnitude 1 keep their squares
    // from overflowing or underflowing.
    let scale = q.iter().flatten().fold(zero, |m, c| m.max(c.abs()));
    let inv = f64x4::splat(1.0) / scale;
    let [[ax, bx, ex], [ay, by, ey]] = q.map(|q| q.map(|c| c * inv));
    let quadratic = (ax.abs() + ay.abs())
        .simd_gt(f64x4::splat(1e-14) * (bx.abs() + by.abs() + ex.abs() + ey.abs()));
    // b² - 4ae and its square root, on the side that adds to b without cancelling.
    let (four, half) = (f64x4::splat(4.0), f64x4::splat(0.5));
    let (dx, dy) = (
        bx * bx - by * by - four * (ax * ex - ay * ey),
        f64x4::splat(2.0) * bx * by - four * (ax * ey + ay * ex),
    );
    let m = (dx * dx + dy * dy).sqrt();
    let sign = f64x4::splat(-0.0);
    let (sx, sy) = ((half * (m + dx)).sqrt(), (half * (m - dx)).sqrt());
    let sy = sy.abs() | (dy & sign);
    let side = f64x4::splat(1.0) | ((bx * sx + by * sy) & sign);
    let (sx, sy) = (side * sx, side * sy);
    let (qx, qy) = (-half * (bx + sx), -half * (by + sy));
    let div = |(nx, ny): (f64x4, f64x4), (dx, dy): (f64x4, f64x4)| {
        let r = f64x4::splat(1.0) / (dx * dx + dy * dy);
        ((nx * dx + ny * dy) * r, (ny * dx - nx * dy) * r)
    };
    let general = scale.simd_gt(zero)
        & scale.is_finite()
        & inv.is_finite()
        & quadratic
        & (qx.simd_ne(zero) | qy.simd_ne(zero));
    ([div((qx, qy), (ax, ay)), div((ex, ey), (qx, qy))], general)
}

/// The cases of [`roots`] that [`general`] leaves.
fn special(q: &Quadratics) -> Roots {
    let scale = q.iter().flatten().fold(0.0, |m: f64, c| m.max(c.abs()));
    if scale == 0.0 || !scale.is_finite() {
        return [NONE; 2];
    }
    let normal = q.map(|q| q.map(|c| c / scale));
    let [[ax, bx, ex], [ay, by, ey]] = normal;
    if ax.abs() + ay.abs() <= 1e-14 * (bx.abs() + by.abs() + ex.abs() + ey.abs()) {
        // A linear x' + i y': one root, -e / b.
        let bb = bx * bx + by * by;
        if bb == 0.0 {
            return [NONE; 2];
        }
        return [(-(ex * bx + ey * by) / bb, (ex * by - ey * bx) / bb), NONE];
    }
    // Of scale 1 now and of degree two: the general case, but where `q` vanishes (b = 0 and
    // ae = 0 with a ≠ 0: e = 0, a double root at 0).
    general_one(&normal).unwrap_or([(0.0, 0.0); 2])
}

/// Whether both roots are finite (else the caller measures another way).
pub(super) fn finite(roots: &Roots) -> bool {
    roots
        .iter()
        .all(|&(re, im)| re.is_finite() && im.is_finite())
}

/// The length over [lo, hi] alone: [`plan`]'s pieces, each by [`piece`].
pub(super) fn length(q: &Quadratics, roots: &Roots, lo: f64, hi: f64) -> f64 {
    let (mid, half) = (0.5 * (lo + hi), 0.5 * (hi - lo));
    if far(roots, mid, half) {
        // What `plan` would find, without its steps (most of `--spacing`'s measures).
        return piece(q, mid, half, &TABLE.rules[0]);
    }
    let mut sum = 0.0;
    plan(roots, lo, hi, &mut |mid, half, rule| {
        sum += piece(q, mid, half, rule)
    });
    sum
}

/// Whether every root `z` of `mid ± half` (on [-1, 1]) lies beyond the fewest nodes'
/// ellipse, as it does where `|z|² ≥ α²` of that ellipse (since `α ≥ |z|`): known without a
/// square root.
#[inline(always)]
fn far(roots: &Roots, mid: f64, half: f64) -> bool {
    let far = TABLE.a2[0] * half * half;
    roots
        .iter()
        .all(|&(re, im)| (re - mid) * (re - mid) + im * im >= far)
}

/// The pieces of [lo, hi], given the roots of `x' + i y'`: each `(mid, half, rule)` handed
/// to `take` in order, with the rule of fewest nodes whose bound is met, cut where none is.
pub(super) fn plan(roots: &Roots, lo: f64, hi: f64, take: &mut impl FnMut(f64, f64, &Rule)) {
    plan_from(roots, Open { lo, hi, cuts: 0 }, take);
}

fn plan_from(roots: &Roots, open: Open, take: &mut impl FnMut(f64, f64, &Rule)) {
    match open.step(need(roots, open.lo, open.hi)) {
        Ok((mid, half, rule)) => take(mid, half, rule),
        Err((left, right)) => {
            plan_from(roots, left, take);
            plan_from(roots, right, take);
        }
    }
}

/// A piece not planned yet: [lo, hi], and the cuts that made it.
#[derive(Clone, Copy)]
struct Open {
    lo: f64,
    hi: f64,
    cuts: u32,
}

impl Open {
    /// The piece as `(mid, half, rule)` given its [`need`], or its two halves where no rule
    /// is enough: cut at the nearest root's real part, or a little in from the end nearer it.
    #[inline(always)]
    fn step(
        self,
        (rule, nearest): (usize, f64),
    ) -> Result<(f64, f64, &'static Rule), (Open, Open)> {
        let Open { lo, hi, cuts } = self;
        if rule < RULES || cuts >= MAX_CUTS {
            return Ok((
                0.5 * (lo + hi),
                0.5 * (hi - lo),
                &TABLE.rules[rule.min(RULES - 1)],
            ));
        }
        let width = hi - lo;
        let cut = if nearest > lo + width / 16.0 && nearest < hi - width / 16.0 {
            nearest
        } else if nearest <= 0.5 * (lo + hi) {
            lo + width * IN_FROM_END
        } else {
            hi - width * IN_FROM_END
        };
        let cuts = cuts + 1;
        Err((Open { lo, hi: cut, cuts }, Open { lo: cut, hi, cuts }))
    }
}

/// The rule that [lo, hi] needs (as an index of [`TABLE`]; `RULES` where none is enough),
/// and, where no rule is enough, the real part of the root that asks the most.
#[inline(always)]
fn need(roots: &Roots, lo: f64, hi: f64) -> (usize, f64) {
    let (mid, half) = (0.5 * (lo + hi), 0.5 * (hi - lo));
    if far(roots, mid, half) {
        return (0, mid);
    }
    need4([roots; 4], [Open { lo, hi, cuts: 0 }; 4])[0]
}

/// [`need`] of four pieces at once, without its shortcut and without branches: planning
/// many pieces in a row, the processor goes on to the next while this one's arithmetic
/// finishes.
#[inline(always)]
fn need4(roots: [&Roots; 4], open: [Open; 4]) -> [(usize, f64); 4] {
    let (lo, hi) = (
        f64x4::from(open.map(|o| o.lo)),
        f64x4::from(open.map(|o| o.hi)),
    );
    let (one, half) = (f64x4::splat(1.0), f64x4::splat(0.5));
    let (mid, width) = (half * (lo + hi), half * (hi - lo));
    let inv = one / width;
    // The smallest ellipse through a root (its α²), and that root's real part.
    let (mut level, mut nearest) = (f64x4::splat(f64::INFINITY), mid);
    for r in 0..2 {
        let (re, im) = (
            f64x4::from(roots.map(|x| x[r].0)),
            f64x4::from(roots.map(|x| x[r].1)),
        );
        let (x, y) = ((re - mid) * inv, im * inv);
        // x²/α² + y²/(α² − 1) = 1, a quadratic in α².
        let (x2, sum) = (x * x, x * x + y * y + one);
        let a2 = half
            * (sum
                + (sum * sum - f64x4::splat(4.0) * x2)
                    .max(f64x4::splat(0.0))
                    .sqrt());
        // A root on the real line at or beyond an end leaves the speed linear through
        // it: |u - z| is u - z or z - u over the whole piece.
        let beyond =
            y.abs().simd_le(f64x4::splat(1e-8)) & x.abs().simd_ge(f64x4::splat(1.0 - 1e-9));
        let closer = a2.simd_lt(level) & !beyond;
        level = closer.select(a2, level);
        nearest = closer.select(re, nearest);
    }
    // The ellipses are nested, largest (fewest nodes) first: those around the root belong
    // to rules too few for it.
    let rule = TABLE
        .a2
        .iter()
        .fold(f64x4::splat(0.0), |n, &a2| {
            n + (level.simd_lt(f64x4::splat(a2)) & one)
        })
        .to_array();
    let nearest = nearest.to_array();
    std::array::from_fn(|l| (rule[l] as usize, nearest[l]))
}

/// `dp/du` at `mid + half v` as `c0 + c1 v + c2 v²` per coordinate: `[c0, c1, c2]`.
fn local(q: &Quadratics, mid: f64, half: f64) -> [[f64; 3]; 2] {
    q.map(|[a, b, e]| {
        [
            (a * mid + b) * mid + e,
            (2.0 * a * mid + b) * half,
            a * half * half,
        ]
    })
}

/// The speed at the nodes ±x of one pair: `|c0 + c1 x + c2 x²| + |c0 − c1 x + c2 x²|`.
#[inline(always)]
fn pair(c: [[f64; 3]; 2], x: f64, x2: f64) -> f64 {
    let [[c0x, c1x, c2x], [c0y, c1y, c2y]] = c;
    let (ex, ox) = (c0x + c2x * x2, c1x * x);
    let (ey, oy) = (c0y + c2y * x2, c1y * x);
    let plus = (ex + ox) * (ex + ox) + (ey + oy) * (ey + oy);
    let minus = (ex - ox) * (ex - ox) + (ey - oy) * (ey - oy);
    plus.sqrt() + minus.sqrt()
}

/// The length of the piece `mid ± half` by `rule`, alone.
pub(super) fn piece(q: &Quadratics, mid: f64, half: f64, rule: &Rule) -> f64 {
    half * weighed(local(q, mid, half), rule)
}

/// The rule's weighted sum of the speed `|c0 + c1 v + c2 v²|` over its nodes (on [-1, 1]).
#[inline(always)]
fn weighed(c: [[f64; 3]; 2], rule: &Rule) -> f64 {
    let mut sum = 0.0;
    for (x, w) in rule.nodes() {
        sum += w * pair(c, x, x * x);
    }
    sum
}

/// A piece waiting for its rule: `dp/du` on it as [`local`] gives it (flattened), its half
/// width, and the entry of the output it adds to.
struct Piece {
    c: [f64; 6],
    half: f64,
    to: usize,
}

/// Segments gathered, then their roots found four at a time, their pieces planned all
/// together a round of cuts at a time (so that the branches of planning wait on no long
/// chain of arithmetic), and evaluated by rule, many pieces side by side.
#[derive(Default)]
pub(super) struct Gather {
    waiting: Vec<(Quadratics, usize)>,
    roots: Vec<Roots>,
    open: Vec<(usize, Open)>,
    next: Vec<(usize, Open)>,
    needs: Vec<(usize, f64)>,
    pieces: Vec<Vec<Piece>>,
    count: usize,
    left: Vec<usize>,
}

/// Segments planned together.
const PLAN: usize = 256;

impl Gather {
    /// Adds segment `q`'s length to `out[to]`, at the latest in [`Gather::finish`].
    pub(super) fn segment(&mut self, q: &Quadratics, to: usize, out: &mut [f64]) {
        self.waiting.push((*q, to));
        if self.waiting.len() >= PLAN {
            self.plan();
            if self.count >= GATHER {
                self.evaluate(out);
            }
        }
    }

    /// Everything gathered, added to `out`; the entries left out, whose roots were not
    /// finite, for the caller to measure another way.
    pub(super) fn finish(&mut self, out: &mut [f64]) -> &[usize] {
        self.plan();
        self.evaluate(out);
        &self.left
    }

    /// Roots and plans of the segments waiting, compiled for AVX2 where the CPU has it.
    fn plan(&mut self) {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            #[allow(unsafe_code)]
            // SAFETY: the CPU has AVX2, the one feature `plan_avx2` is compiled for.
            unsafe {
                self.plan_avx2()
            };
            return;
        }
        self.plan_lanes();
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn plan_avx2(&mut self) {
        self.plan_lanes();
    }

    #[inline(always)]
    fn plan_lanes(&mut self) {
        if self.pieces.is_empty() {
            self.pieces.resize_with(RULES, Vec::new);
        }
        self.roots.clear();
        for four in self.waiting.chunks(4) {
            let q = std::array::from_fn(|l| &four[l.min(four.len() - 1)].0);
            let found = roots4(q);
            match four.len() {
                4 => self.roots.extend(found),
                n => self.roots.extend_from_slice(&found[..n]),
            }
        }
        self.open.clear();
        for (i, roots) in self.roots.iter().enumerate() {
            if finite(roots) {
                self.open.push((
                    i,
                    Open {
                        lo: 0.0,
                        hi: 1.0,
                        cuts: 0,
                    },
                ));
            } else {
                self.left.push(self.waiting[i].1);
            }
        }
        while !self.open.is_empty() {
            self.needs.clear();
            for four in self.open.chunks(4) {
                let at = |l: usize| four[l.min(four.len() - 1)];
                let needs = need4(
                    std::array::from_fn(|l| &self.roots[at(l).0]),
                    std::array::from_fn(|l| at(l).1),
                );
                match four.len() {
                    4 => self.needs.extend(needs),
                    n => self.needs.extend_from_slice(&needs[..n]),
                }
            }
            self.next.clear();
            for (&(i, open), &need) in self.open.iter().zip(&self.needs) {
                match open.step(need) {
                    Ok((mid, half, rule)) => {
                        let (q, to) = &self.waiting[i];
                        self.pieces[rule.pairs - 2].push(Piece {
                            c: *local(q, mid, half).as_flattened().as_array().expect("six"),
                            half,
                            to: *to,
                        });
                        self.count += 1;
                    }
                    Err((left, right)) => self.next.extend([(i, left), (i, right)]),
                }
            }
            std::mem::swap(&mut self.open, &mut self.next);
        }
        self.waiting.clear();
    }

    fn evaluate(&mut self, out: &mut [f64]) {
        for (rule, pieces) in TABLE.rules.iter().zip(&mut self.pieces) {
            evaluate(rule, pieces, out);
            pieces.clear();
        }
        self.count = 0;
    }
}

/// Each piece's length by `rule` added to `out`, with AVX2 where the CPU has it.
fn evaluate(rule: &Rule, pieces: &[Piece], out: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        #[allow(unsafe_code)]
        // SAFETY: the CPU has AVX2, the one feature `evaluate_avx2` is compiled for.
        unsafe {
            evaluate_avx2(rule, pieces, out)
        };
        return;
    }
    evaluate_lanes(rule, pieces, out);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn evaluate_avx2(rule: &Rule, pieces: &[Piece], out: &mut [f64]) {
    evaluate_lanes(rule, pieces, out);
}

/// Pieces side by side in lanes of four, each one's sum in the order [`piece`] takes.
#[inline(always)]
fn evaluate_lanes(rule: &Rule, pieces: &[Piece], out: &mut [f64]) {
    const LANES: usize = 4;
    let mut fours = pieces.chunks_exact(LANES);
    for four in &mut fours {
        let c: [[f64; LANES]; 6] = std::array::from_fn(|k| std::array::from_fn(|l| four[l].c[k]));
        let mut sum = [0.0; LANES];
        for (x, w) in rule.nodes() {
            let x2 = x * x;
            for l in 0..LANES {
                let lane = [[c[0][l], c[1][l], c[2][l]], [c[3][l], c[4][l], c[5][l]]];
                sum[l] += w * pair(lane, x, x2);
            }
        }
        for (p, sum) in four.iter().zip(sum) {
            out[p.to] += p.half * sum;
        }
    }
    for p in fours.remainder() {
        let c = [[p.c[0], p.c[1], p.c[2]], [p.c[3], p.c[4], p.c[5]]];
        out[p.to] += p.half * weighed(c, rule);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Quadratics of every kind the roots meet: random, of one degree less, constant, zero,
    /// with a double root at 0, and at scales from 1e-300 to 1e300.
    fn kinds() -> Vec<Quadratics> {
        let mut rng = crate::testing::random::Rng::new(3);
        let mut all = vec![];
        for i in 0..4000 {
            let mut q: Quadratics = [[0.0; 3]; 2].map(|c| c.map(|_| rng.uniform(-1.0, 1.0)));
            match i % 8 {
                1 => q.iter_mut().for_each(|c| c[0] = 0.0),
                2 => q.iter_mut().for_each(|c| c[..2].fill(0.0)),
                3 => q = [[0.0; 3]; 2],
                4 => q.iter_mut().for_each(|c| c[1..].fill(0.0)),
                5 => q.iter_mut().flatten().for_each(|c| *c *= 1e-300),
                6 => q.iter_mut().flatten().for_each(|c| *c *= 1e300),
                7 => q.iter_mut().for_each(|c| c[0] *= 1e-15),
                _ => {}
            }
            all.push(q);
        }
        all
    }

    /// Four segments' roots in lanes are what each segment's alone are, bit for bit, and so
    /// is what four pieces need (the rule, and where to cut when none is enough).
    #[test]
    fn lanes_find_what_one_finds() {
        let bits = |r: &Roots| r.map(|(re, im)| (re.to_bits(), im.to_bits()));
        let mut rng = crate::testing::random::Rng::new(5);
        for four in kinds().chunks_exact(4) {
            let lanes = roots4(std::array::from_fn(|l| &four[l]));
            let opens: [Open; 4] = std::array::from_fn(|_| {
                let (a, b) = (rng.uniform(0.0, 1.0), rng.uniform(0.0, 1.0));
                Open {
                    lo: a.min(b),
                    hi: a.max(b),
                    cuts: 0,
                }
            });
            let needs = need4(std::array::from_fn(|l| &lanes[l]), opens);
            for l in 0..4 {
                let alone = roots(&four[l]);
                assert_eq!(bits(&lanes[l]), bits(&alone), "{:?}", four[l]);
                let (rule, nearest) = need(&alone, opens[l].lo, opens[l].hi);
                assert_eq!(needs[l].0, rule);
                if rule == RULES {
                    assert_eq!(needs[l].1.to_bits(), nearest.to_bits());
                }
            }
        }
    }

    /// [`Gather`] gives each segment the length that [`plan`] and [`piece`] give it alone,
    /// but for the order of the pieces' sum.
    #[test]
    fn gathered_lengths_are_planned_lengths() {
        let all = kinds();
        let mut gather = Gather::default();
        let mut out = vec![0.0; all.len()];
        for (to, q) in all.iter().enumerate() {
            gather.segment(q, to, &mut out);
        }
        let left = gather.finish(&mut out).to_vec();
        for (to, q) in all.iter().enumerate() {
            let r = roots(q);
            if !finite(&r) {
                assert!(left.contains(&to));
                continue;
            }
            let mut alone = 0.0;
            plan(&r, 0.0, 1.0, &mut |mid, half, rule| {
                alone += piece(q, mid, half, rule)
            });
            // (At 1e300 both overflow to infinity.)
            let close = out[to] == alone || (out[to] - alone).abs() <= 1e-15 * alone;
            assert!(close, "{to}: {} vs {alone}", out[to]);
        }
    }

    /// Each rule integrates every power up to `2n − 1` on [-1, 1].
    #[test]
    fn the_rules_are_gauss_legendre() {
        for rule in TABLE.rules.iter() {
            let n = 2 * rule.pairs;
            for k in (0..2 * n).step_by(2) {
                let got: f64 = rule.nodes().map(|(x, w)| 2.0 * w * x.powi(k as i32)).sum();
                let exact = 2.0 / (k as f64 + 1.0);
                assert!(
                    (got - exact).abs() < 2e-15,
                    "{n} nodes, x^{k}: {got} vs {exact}"
                );
            }
        }
        // Two nodes of the 8-point rule, as tabulated.
        let mut x: Vec<f64> = rule8().nodes().map(|(x, _)| x).collect();
        x.sort_by(f64::total_cmp);
        assert!((x[0] - 0.1834346424956498).abs() <= 1.2e-16);
        assert!((x[3] - 0.9602898564975362).abs() <= 1.2e-16);
    }

    /// The 32-point rule on [lo, hi], halved until the halves agree with the whole to
    /// 1e-14 (each half then nearer still): far closer than the bound asks.
    fn reference(q: &Quadratics, lo: f64, hi: f64) -> f64 {
        let rule = &TABLE.rules[RULES - 1];
        let whole = piece(q, 0.5 * (lo + hi), 0.5 * (hi - lo), rule);
        let m = 0.5 * (lo + hi);
        let halves = piece(q, 0.5 * (lo + m), 0.5 * (m - lo), rule)
            + piece(q, 0.5 * (m + hi), 0.5 * (hi - m), rule);
        if (halves - whole).abs() <= 1e-14 * halves || hi - lo < 1e-9 {
            return halves;
        }
        reference(q, lo, m) + reference(q, m, hi)
    }

    /// Every piece that the plan makes on 2 000 splines of the benchmark batch (30 000
    /// segments), on each rule, is within the target of its length (with the rounding
    /// allowed of a piece shorter than 1e-4 of its segment, where a near-cusp makes the speed
    /// the small difference of large terms): the bound that the plan trusts holds.
    #[test]
    fn the_bound_holds_on_the_benchmark_pieces() {
        let curves = crate::solve(crate::testing::random::uniform(2, 2_000, 16, 1));
        let (mut worst, mut used) = ([0.0_f64; RULES], [0usize; RULES]);
        for s in 0..curves.len() {
            for k in 0..curves.segments(s) {
                let q = super::super::Segment::new(&curves, s, k).planar();
                let whole = reference(&q, 0.0, 1.0);
                plan(&roots(&q), 0.0, 1.0, &mut |mid, half, rule| {
                    let got = piece(&q, mid, half, rule);
                    let exact = reference(&q, mid - half, mid + half);
                    let i = rule.pairs - 2;
                    // Within the target of the piece's length, beside the rounding of
                    // a speed near zero that cancels larger terms (next to a cusp).
                    let e = (got - exact).abs() / (exact + 1e-4 * whole);
                    worst[i] = worst[i].max(e);
                    used[i] += 1;
                });
            }
        }
        eprintln!("{:?}\n{:?}", used, worst.map(|w| format!("{w:.1e}")));
        for i in 0..RULES {
            assert!(
                worst[i] <= TARGET,
                "{} nodes: {:e} of the piece over {} pieces",
                2 * i + 4,
                worst[i],
                used[i]
            );
        }
        assert!(used.iter().filter(|&&n| n > 0).count() >= 12, "{used:?}");
    }
}
