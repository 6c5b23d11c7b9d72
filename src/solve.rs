//! Slopes on the CPU in f64: an O(n) tridiagonal (Thomas) solve per spline, cyclic
//! (Sherman–Morrison) for periodic splines; central differences for Catmull-Rom.
//!
//! With `h_i = x_{i+1} - x_i` and `δ_i = (P_{i+1} - P_i) / h_i`, interior rows are
//! `h_i m_{i-1} + 2 (h_{i-1} + h_i) m_i + h_{i-1} m_{i+1} = 3 (h_i δ_{i-1} + h_{i-1} δ_i)`;
//! the end rows follow SciPy's `CubicSpline`.

mod columns;
mod local;

use rayon::prelude::*;

use crate::batch::{Batch, End, Kind, Parts, Row};
use crate::curves::Curves;
use crate::error::F32_LIMIT;

pub use columns::solve_columns;

/// Nodes (or samples) a parallel task handles at once: large enough to amortise scheduling.
const ITEMS_PER_TASK: usize = 1 << 14;

/// Solves the slopes of every spline of `batch`.
pub fn solve(batch: Batch) -> Curves {
    solve_reusing(batch, Vec::new())
}

/// Solves like [`solve`], writing the slopes into `spare` (the memory of an earlier
/// result, from [`Curves::into_spare`]) when it is large enough. Fresh memory costs a page
/// fault per 4 KiB on first touch — on a 2-core VM more than the solve itself — so a
/// caller that solves batch after batch should hand the memory back.
pub fn solve_reusing(batch: Batch, spare: Vec<f64>) -> Curves {
    let dim = batch.dim();
    let mut parts = batch.into_parts();
    if parts.kinds.contains(&Kind::Periodic) {
        parts.points = close_loops(&parts.points, &parts.node_offsets, &parts.kinds, dim);
    }
    // Every slope is written below: only growth needs initialising.
    let mut slopes = spare;
    slopes.resize(parts.knots.len() * dim, 0.0);
    slopes.truncate(parts.knots.len() * dim);
    let tasks = split_runs(&mut slopes, &parts.node_offsets, dim);
    let out_of_range = tasks
        .into_par_iter()
        .map_init(Scratch::default, |scratch, (splines, out)| {
            crate::with_dim!(dim, D => task::<D>(&parts, splines, out, scratch))
        })
        .flatten()
        .min_by_key(|bad| bad.0);
    let point_out_of_range = points_beyond_f32(&parts.points, &parts.node_offsets, dim);
    Curves {
        dim,
        closed: parts.kinds.iter().map(|&k| k == Kind::Periodic).collect(),
        node_offsets: parts.node_offsets,
        knots: parts.knots,
        points: parts.points,
        slopes,
        out_of_range,
        point_out_of_range,
    }
}

/// The first (spline, point, value) beyond [`F32_LIMIT`] of the points in node layout.
fn points_beyond_f32(
    points: &[f64],
    node_offsets: &[usize],
    dim: usize,
) -> Option<(usize, usize, f64)> {
    let (node, value) = crate::batch::beyond_f32(points, dim)?;
    let spline = node_offsets.partition_point(|&o| o <= node) - 1;
    Some((spline, node - node_offsets[spline], value))
}

/// Like splines solved together: uniform knots, one end condition, one length.
struct Group {
    key: (u8, usize),
    /// First node of the group, relative to the task's output.
    start: usize,
    splines: std::ops::Range<usize>,
}

/// Splines of one group substituted together: their rows interleaved, so that the
/// dependency chains of the substitution run side by side.
const GROUP: usize = 4;

/// The factorisation key of a spline whose substitution can wait for its group.
fn group_key(kind: Kind, uniform: bool, n: usize) -> Option<(u8, usize)> {
    let kind = match kind {
        Kind::Natural => 0,
        Kind::Clamped => 1,
        Kind::NotAKnot if n > 2 => 2,
        _ => return None,
    };
    uniform.then_some((kind, n))
}

/// Solves the splines of one parallel task into `out` (their slopes); returns the first
/// (spline, node, value) the f32 evaluators could not represent.
fn task<const D: usize>(
    parts: &Parts,
    splines: std::ops::Range<usize>,
    out: &mut [f64],
    s: &mut Scratch,
) -> Option<(usize, usize, f64)> {
    let offsets = &parts.node_offsets;
    let base = offsets[splines.start];
    let mut first_bad = None;
    let mut group: Option<Group> = None;
    let flush = |group: Group,
                 out: &mut [f64],
                 s: &Scratch,
                 first_bad: &mut Option<(usize, usize, f64)>| {
        let n = group.key.1;
        let m = &mut out[group.start * D..(group.start + group.splines.len() * n) * D];
        s.substitute_group::<D>(bytemuck::cast_slice_mut(m), n);
        for (spline, m) in group.splines.zip(m.chunks_exact(n * D)) {
            if first_bad.is_none() {
                *first_bad = beyond_f32(Unit, n, m, D).map(|(node, value)| (spline, node, value));
            }
        }
    };
    for sp in splines {
        let nodes = offsets[sp]..offsets[sp + 1];
        let (kind, uniform) = (parts.kinds[sp], parts.uniform[sp]);
        let key = group_key(kind, uniform, nodes.len());
        let end = parts.end(sp);
        if let Some(g) = group.take_if(|g| Some(g.key) != key || g.splines.len() == GROUP) {
            flush(g, out, s, &mut first_bad);
        }
        let p = &parts.points[nodes.start * D..nodes.end * D];
        let m = &mut out[(nodes.start - base) * D..(nodes.end - base) * D];
        let bad = if uniform {
            spline::<D, _>(end, Unit, p, m, s, key.is_some())
        } else {
            spline::<D, _>(end, Knotted(&parts.knots[nodes.clone()]), p, m, s, false)
        };
        match (key, &mut group) {
            (Some(_), Some(g)) => g.splines.end += 1,
            (Some(key), None) => {
                group = Some(Group {
                    key,
                    start: nodes.start - base,
                    splines: sp..sp + 1,
                })
            }
            (None, _) if first_bad.is_none() => {
                first_bad = bad.map(|(node, value)| (sp, node, value))
            }
            (None, _) => {}
        }
    }
    if let Some(g) = group {
        flush(g, out, s, &mut first_bad);
    }
    first_bad
}

/// The first node whose slope `m`, or `h m` for a neighbouring knot gap `h`, or `1 / h`,
/// exceeds [`F32_LIMIT`]: the f32 evaluators would overflow there. One pass of maxima;
/// the node is looked for only when a bound fails.
fn beyond_f32<G: Gaps>(g: G, nodes: usize, m: &[f64], dim: usize) -> Option<(usize, f64)> {
    let (mut h_min, mut h_max) = (1.0f64, 1.0f64);
    if !G::UNIFORM {
        h_min = f64::INFINITY;
        for i in 0..nodes - 1 {
            h_min = h_min.min(g.h(i));
            h_max = h_max.max(g.h(i));
        }
    }
    // Four running maxima, so that the loop vectorises (a single one is a dependency
    // chain of compare-and-selects; the order of a max does not matter).
    let (quads, rest) = m.as_chunks::<4>();
    let mut lanes = [0.0f64; 4];
    for q in quads {
        for (lane, v) in lanes.iter_mut().zip(q) {
            *lane = if v.abs() > *lane { v.abs() } else { *lane };
        }
    }
    let m_max = lanes
        .iter()
        .chain(rest)
        .fold(0.0f64, |a, v| if v.abs() > a { v.abs() } else { a });
    if m_max * h_max <= F32_LIMIT && h_min * F32_LIMIT >= 1.0 {
        return None;
    }
    for (i, slope) in m.chunks_exact(dim).enumerate() {
        let near = g.h(if i + 1 < nodes { i } else { i - 1 });
        let far = if i > 0 { g.h(i - 1).max(near) } else { near };
        if let Some(&v) = slope
            .iter()
            .find(|v| v.is_nan() || v.abs() * far.max(1.0) > F32_LIMIT)
        {
            return Some((i, v));
        }
        if near * F32_LIMIT < 1.0 {
            return Some((i, 1.0 / near));
        }
    }
    None
}

/// Points in node layout: a periodic spline's first point is repeated as its last node.
fn close_loops(points: &[f64], node_offsets: &[usize], kinds: &[Kind], dim: usize) -> Vec<f64> {
    let mut out = Vec::with_capacity(node_offsets[kinds.len()] * dim);
    let mut start = 0;
    for (s, &kind) in kinds.iter().enumerate() {
        let closed = kind == Kind::Periodic;
        let n = node_offsets[s + 1] - node_offsets[s] - usize::from(closed);
        let p = &points[start * dim..(start + n) * dim];
        out.extend_from_slice(p);
        if closed {
            out.extend_from_slice(&p[..dim]);
        }
        start += n;
    }
    out
}

/// Splits `values` (`dim` per item, spline `s` owning items `offsets[s]..offsets[s + 1]`)
/// into runs of whole splines of about [`ITEMS_PER_TASK`] items each, for parallel tasks.
pub(crate) fn split_runs<'a, T>(
    values: &'a mut [T],
    node_offsets: &[usize],
    dim: usize,
) -> Vec<(std::ops::Range<usize>, &'a mut [T])> {
    let splines = node_offsets.len() - 1;
    let mut tasks = Vec::new();
    let mut rest = values;
    let mut first = 0;
    while first < splines {
        let target = node_offsets[first] + ITEMS_PER_TASK;
        let last = node_offsets[first + 1..]
            .partition_point(|&o| o <= target)
            .max(1)
            + first;
        let len = (node_offsets[last] - node_offsets[first]) * dim;
        let (head, tail) = std::mem::take(&mut rest).split_at_mut(len);
        tasks.push((first..last, head));
        rest = tail;
        first = last;
    }
    tasks
}

/// Work space reused across the splines of one task, with the factorisation of the last
/// matrix: for uniform knots it depends only on the end condition and the point count, so
/// a batch of like splines factors once per task and then only substitutes.
#[derive(Default)]
struct Scratch {
    lower: Vec<f64>,
    diag: Vec<f64>,
    upper: Vec<f64>,
    /// `1 / pivot` of each row.
    inv_pivot: Vec<f64>,
    /// `upper / pivot` of each row.
    ratio: Vec<f64>,
    /// `lower / pivot` of each row.
    elimination: Vec<f64>,
    /// Periodic: the Sherman–Morrison vector `z = T⁻¹ u`, and `(beta / gamma, 1 / denominator)`.
    z: Vec<[f64; 1]>,
    correction: (f64, f64),
    /// (end condition, rows) of the factorisation held, when its knots were uniform.
    cached: Option<(u8, usize)>,
}

impl Scratch {
    fn rows(&mut self, n: usize) {
        for v in [&mut self.lower, &mut self.diag, &mut self.upper] {
            v.clear();
            v.resize(n, 0.0);
        }
    }

    /// Factors the tridiagonal matrix in `lower`, `diag`, `upper` (Thomas, no pivoting:
    /// the systems here are diagonally dominant, or — not-a-knot's first row — become so
    /// after one step).
    fn factor(&mut self) {
        let n = self.diag.len();
        self.inv_pivot.resize(n, 0.0);
        self.ratio.resize(n, 0.0);
        self.elimination.resize(n, 0.0);
        let mut prev = 0.0;
        for i in 0..n {
            let w = 1.0 / (self.diag[i] - self.lower[i] * prev);
            self.inv_pivot[i] = w;
            self.elimination[i] = self.lower[i] * w;
            prev = self.upper[i] * w;
            self.ratio[i] = prev;
        }
    }

    /// Solves the factored system in place: `m` holds the right-hand sides on entry.
    fn substitute<const D: usize>(&self, m: &mut [[f64; D]]) {
        let n = m.len();
        let (e, w, ratio) = (
            &self.elimination[..n],
            &self.inv_pivot[..n],
            &self.ratio[..n],
        );
        // (rhs - lower m[i-1]) / pivot, with the products off the dependency chain.
        let mut prev = [0.0; D];
        for ((mi, &w), &e) in m.iter_mut().zip(w).zip(e) {
            *mi = std::array::from_fn(|c| mi[c] * w - e * prev[c]);
            prev = *mi;
        }
        let mut next = [0.0; D];
        for (mi, &r) in m.iter_mut().zip(ratio).rev() {
            *mi = std::array::from_fn(|c| mi[c] - r * next[c]);
            next = *mi;
        }
    }

    /// Substitutes a group of splines of `n` nodes each, laid end to end in `m`, all with
    /// the held factorisation: [`GROUP`] at a time with their rows interleaved.
    fn substitute_group<const D: usize>(&self, m: &mut [[f64; D]], n: usize) {
        for block in m.chunks_mut(GROUP * n) {
            if block.len() == GROUP * n {
                self.substitute_wide::<D, GROUP>(block, n);
            } else {
                block
                    .chunks_exact_mut(n)
                    .for_each(|one| self.substitute(one));
            }
        }
    }

    /// [`Scratch::substitute`] on `K` splines at once.
    fn substitute_wide<const D: usize, const K: usize>(&self, block: &mut [[f64; D]], n: usize) {
        let (e, w, ratio) = (
            &self.elimination[..n],
            &self.inv_pivot[..n],
            &self.ratio[..n],
        );
        let mut prev = [[0.0; D]; K];
        for i in 0..n {
            for (k, prev) in prev.iter_mut().enumerate() {
                let v = &mut block[k * n + i];
                *v = std::array::from_fn(|c| v[c] * w[i] - e[i] * prev[c]);
                *prev = *v;
            }
        }
        let mut next = [[0.0; D]; K];
        for i in (0..n).rev() {
            for (k, next) in next.iter_mut().enumerate() {
                let v = &mut block[k * n + i];
                *v = std::array::from_fn(|c| v[c] - ratio[i] * next[c]);
                *next = *v;
            }
        }
    }

    /// Whether the held factorisation is that of (`kind`, `n`) with uniform knots.
    fn holds(&self, uniform: bool, kind: u8, n: usize) -> bool {
        uniform && self.cached == Some((kind, n))
    }
}

/// The slopes `m` of one spline with knot gaps `g` and points `p` (one per node); returns
/// the first node the f32 evaluators could not represent (see [`beyond_f32`]). With
/// `defer`, only the right-hand sides are formed: the caller substitutes the group.
fn spline<const D: usize, G: Gaps>(
    end: &End,
    g: G,
    p: &[f64],
    m: &mut [f64],
    s: &mut Scratch,
    defer: bool,
) -> Option<(usize, f64)> {
    let p: &[[f64; D]] = bytemuck::cast_slice(p);
    let mv: &mut [[f64; D]] = bytemuck::cast_slice_mut(m);
    match end {
        End::Tangents(t) => mv.copy_from_slice(bytemuck::cast_slice(t)),
        End::CatmullRom => catmull_rom(g, p, mv),
        End::Periodic => periodic(g, p, mv, s),
        End::Natural | End::Clamped { .. } | End::NotAKnot | End::Pair { .. } => {
            open(end, g, p, mv, s, defer)
        }
        End::Pchip => local::pchip(g, p, mv),
        End::Akima => local::akima(g, p, mv, false),
        End::Makima => local::akima(g, p, mv, true),
    }
    if defer {
        return None; // checked when its group is substituted
    }
    beyond_f32(g, m.len() / D, m, D)
}

/// `(b - a) / h`, per coordinate.
#[inline]
fn chord<const D: usize>(a: &[f64; D], b: &[f64; D], h: f64) -> [f64; D] {
    std::array::from_fn(|c| (b[c] - a[c]) / h)
}

/// `m_i = (P_{i+1} - P_{i-1}) / (x_{i+1} - x_{i-1})`, one-sided at the ends.
fn catmull_rom<const D: usize, G: Gaps>(g: G, p: &[[f64; D]], m: &mut [[f64; D]]) {
    let n = m.len();
    m[0] = chord(&p[0], &p[1], g.h(0));
    for i in 1..n - 1 {
        m[i] = chord(&p[i - 1], &p[i + 1], g.h(i - 1) + g.h(i));
    }
    m[n - 1] = chord(&p[n - 2], &p[n - 1], g.h(n - 2));
}

/// The knot gaps `h_i` of one spline: read from its knots, or all 1 for uniform knots,
/// which are then not read at all (they are a sixth of the solve's memory traffic) and
/// whose factorisations are reused from spline to spline.
trait Gaps: Copy {
    /// Whether every gap is 1 (knots `0, 1, 2, ...`).
    const UNIFORM: bool;
    /// `x_{i+1} - x_i`.
    fn h(self, i: usize) -> f64;
}

/// Uniform knots.
#[derive(Clone, Copy)]
struct Unit;

impl Gaps for Unit {
    const UNIFORM: bool = true;
    #[inline]
    fn h(self, _: usize) -> f64 {
        1.0
    }
}

/// Knots as given.
#[derive(Clone, Copy)]
struct Knotted<'a>(&'a [f64]);

impl Gaps for Knotted<'_> {
    const UNIFORM: bool = false;
    #[inline]
    fn h(self, i: usize) -> f64 {
        self.0[i + 1] - self.0[i]
    }
}

/// The interior right-hand sides `3 (h_i δ_{i-1} + h_{i-1} δ_i)` for rows `rows`
/// (indices wrap modulo `segments` for a periodic spline).
fn interior_rhs<const D: usize, G: Gaps>(
    g: G,
    p: &[[f64; D]],
    m: &mut [[f64; D]],
    rows: std::ops::Range<usize>,
    segments: usize,
) {
    let prev = (rows.start + segments - 1) % segments;
    let mut h_prev = g.h(prev);
    let mut d_prev = chord(&p[prev], &p[prev + 1], h_prev);
    // Plain indices over slices cut to length, so that the loop keeps its state in
    // registers (a zip of `windows` went through the stack).
    let (start, end) = (rows.start, rows.end);
    let (p, m) = (&p[start..=end], &mut m[start..end]);
    for i in 0..m.len() {
        let h = g.h(start + i);
        let inv_h = 1.0 / h;
        let d: [f64; D] = std::array::from_fn(|c| (p[i + 1][c] - p[i][c]) * inv_h);
        m[i] = std::array::from_fn(|c| 3.0 * (h * d_prev[c] + h_prev * d[c]));
        (h_prev, d_prev) = (h, d);
    }
}

/// Natural, clamped, not-a-knot and per-end pairs: one tridiagonal system, its end rows
/// as SciPy's `CubicSpline` forms them for each condition.
fn open<const D: usize, G: Gaps>(
    end: &End,
    g: G,
    p: &[[f64; D]],
    m: &mut [[f64; D]],
    s: &mut Scratch,
    defer: bool,
) {
    let n = m.len();
    let h = |i: usize| g.h(i);
    let delta = |i: usize| chord(&p[i], &p[i + 1], h(i));
    let (start, finish) = end.rows().expect("an open end condition");
    let last = n - 1;
    interior_rhs(g, p, m, 1..last, n - 1);
    let given = |v: &[f64]| -> [f64; D] { std::array::from_fn(|c| v[c]) };
    // End rows: (diag, upper) of the first, (lower, diag) of the last, and their sides; the
    // matrix's code (for reusing its factorisation) from the kinds of row.
    let ((d0, u0), (ln, dn), code);
    if let (Row::Natural, Row::Natural) = (start, finish) {
        // The common case, kept short (the general arm below gives the same).
        ((d0, u0), (ln, dn), code) = ((2.0, 1.0), (1.0, 2.0), 16);
        m[0] = delta(0).map(|v| 3.0 * v);
        m[last] = delta(n - 2).map(|v| 3.0 * v);
    } else if n == 3 && matches!((start, finish), (Row::NotAKnot, Row::NotAKnot)) {
        // As SciPy: both conditions fall on the one interior knot; one parabola.
        ((d0, u0), (ln, dn), code) = ((1.0, 1.0), (1.0, 1.0), 2);
        let (a, b) = (delta(0), delta(1));
        m[0] = a.map(|v| 2.0 * v);
        m[2] = b.map(|v| 2.0 * v);
    } else {
        let (h0, hl) = (h(0), h(n - 2));
        let (first, c0) = match start {
            Row::Natural => ((2.0, 1.0), 0),
            Row::Second(_) => ((2.0, 1.0), 1),
            Row::First(_) => ((1.0, 0.0), 2),
            // As SciPy: with two points a not-a-knot end takes the chord's slope.
            Row::NotAKnot if n == 2 => ((1.0, 0.0), 2),
            Row::NotAKnot => ((h(1), h0 + h(1)), 3),
        };
        m[0] = match start {
            Row::Natural => delta(0).map(|v| 3.0 * v),
            Row::Second(v) => {
                let (d, v) = (delta(0), given(v));
                std::array::from_fn(|c| 3.0 * d[c] - 0.5 * v[c] * h0)
            }
            Row::First(v) => given(v),
            Row::NotAKnot if n == 2 => delta(0),
            Row::NotAKnot => {
                let (h1, a, b) = (h(1), delta(0), delta(1));
                let d = h0 + h1;
                std::array::from_fn(|c| ((h0 + 2.0 * d) * h1 * a[c] + h0 * h0 * b[c]) / d)
            }
        };
        let (second, c1) = match finish {
            Row::Natural => ((1.0, 2.0), 0),
            Row::Second(_) => ((1.0, 2.0), 1),
            Row::First(_) => ((0.0, 1.0), 2),
            Row::NotAKnot if n == 2 => ((0.0, 1.0), 2),
            Row::NotAKnot => ((h(n - 3) + hl, h(n - 3)), 3),
        };
        m[last] = match finish {
            Row::Natural => delta(n - 2).map(|v| 3.0 * v),
            Row::Second(v) => {
                let (d, v) = (delta(n - 2), given(v));
                std::array::from_fn(|c| 3.0 * d[c] + 0.5 * v[c] * hl)
            }
            Row::First(v) => given(v),
            Row::NotAKnot if n == 2 => delta(0),
            Row::NotAKnot => {
                let (ha, a2, b2) = (h(n - 3), delta(n - 3), delta(n - 2));
                let e = ha + hl;
                std::array::from_fn(|c| (hl * hl * a2[c] + (2.0 * e + hl) * ha * b2[c]) / e)
            }
        };
        ((d0, u0), (ln, dn), code) = (first, second, 16 + 4 * c0 + c1);
    }
    if !s.holds(G::UNIFORM, code, n) {
        s.rows(n);
        for i in 1..last {
            (s.lower[i], s.diag[i], s.upper[i]) = (h(i), 2.0 * (h(i - 1) + h(i)), h(i - 1));
        }
        (s.diag[0], s.upper[0], s.lower[last], s.diag[last]) = (d0, u0, ln, dn);
        s.factor();
        s.cached = G::UNIFORM.then_some((code, n));
    }
    if !defer {
        s.substitute(m);
    }
}

/// A closed curve of `n` segments (`n + 1` nodes, the last repeating the first): the rows
/// wrap around, giving a cyclic tridiagonal system, solved by Sherman–Morrison on top of
/// the Thomas factorisation of its tridiagonal part.
fn periodic<const D: usize, G: Gaps>(g: G, p: &[[f64; D]], m: &mut [[f64; D]], s: &mut Scratch) {
    let n = m.len() - 1;
    let h = |i: usize| g.h(i);
    if n == 2 {
        // Two points and the way back, as SciPy: one slope everywhere, the chords' mean
        // weighted by the inverse gaps.
        let (a, b) = (chord(&p[0], &p[1], h(0)), chord(&p[1], &p[2], h(1)));
        let t: [f64; D] =
            std::array::from_fn(|c| (a[c] / h(0) + b[c] / h(1)) / (1.0 / h(0) + 1.0 / h(1)));
        m.fill(t);
        return;
    }
    interior_rhs(g, p, m, 0..n, n);
    if !s.holds(G::UNIFORM, 3, n) {
        s.rows(n);
        for i in 0..n {
            let h_prev = h((i + n - 1) % n);
            (s.lower[i], s.diag[i], s.upper[i]) = (h(i), 2.0 * (h_prev + h(i)), h_prev);
        }
        // A = T + u v^T with u = (gamma, 0, .., alpha), v = (1, 0, .., beta / gamma).
        let (alpha, beta) = (s.upper[n - 1], s.lower[0]);
        let gamma = -s.diag[0];
        s.diag[0] -= gamma;
        s.diag[n - 1] -= alpha * beta / gamma;
        s.factor();
        let mut z = std::mem::take(&mut s.z);
        z.clear();
        z.resize(n, [0.0]);
        z[0] = [gamma];
        z[n - 1] = [alpha];
        s.substitute(&mut z);
        let denom = 1.0 + z[0][0] + beta * z[n - 1][0] / gamma;
        s.correction = (beta / gamma, 1.0 / denom);
        s.z = z;
        s.cached = G::UNIFORM.then_some((3, n));
    }
    s.substitute(&mut m[..n]);
    let (ratio, inv_denom) = s.correction;
    let fact: [f64; D] = std::array::from_fn(|c| (m[0][c] + ratio * m[n - 1][c]) * inv_denom);
    for (mi, zi) in m[..n].iter_mut().zip(&s.z) {
        for c in 0..D {
            mi[c] -= fact[c] * zi[0];
        }
    }
    m[n] = m[0];
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::knots::Knots;

    /// DESIGN §1's known answer: the five-point example, natural, uniform.
    #[test]
    fn five_point_example() {
        let mut b = Batch::new(2).unwrap();
        let p = [0.0, 0.0, 1.0, 2.0, 3.0, 3.0, 6.0, 3.0, 8.0, 0.0];
        b.push(&p, End::Natural, &Knots::Uniform).unwrap();
        let c = solve(b);
        let want = [
            23.0 / 28.0,
            9.0 / 4.0,
            19.0 / 14.0,
            1.5,
            11.0 / 4.0,
            0.75,
            37.0 / 14.0,
            -1.5,
            47.0 / 28.0,
            -15.0 / 4.0,
        ];
        for (g, w) in c.slopes(0).iter().zip(want) {
            assert!((g - w).abs() < 1e-14, "{g} vs {w}");
        }
        let e = c.eval(0, 0.5);
        assert!((e.value[0] - 0.433036).abs() < 5e-7);
        assert!((e.value[1] - 1.09375).abs() < 1e-12);
    }

    /// Splines solved in groups (uniform knots, one end, one length) get the slopes each
    /// gets alone, whatever the grouping around them.
    #[test]
    fn groups_match_single_solves() {
        let mut rng = crate::testing::random::Rng::new(5);
        let ends = [End::Natural, End::NotAKnot, End::Periodic, End::CatmullRom];
        let mut batch = Batch::new(2).unwrap();
        let mut singles = Vec::new();
        for i in 0..200 {
            let n = [2, 3, 6, 9][(i / 9) % 4];
            let end = ends[(i / 7) % ends.len()].clone();
            let n = if end == End::Periodic { n.max(3) } else { n };
            let p: Vec<f64> = (0..2 * n).map(|_| rng.uniform(-5.0, 5.0)).collect();
            let knots = if i % 13 == 0 {
                Knots::Chordal
            } else {
                Knots::Uniform
            };
            batch.push(&p, end.clone(), &knots).unwrap();
            let mut one = Batch::new(2).unwrap();
            one.push(&p, end, &knots).unwrap();
            singles.push(solve(one));
        }
        let all = solve(batch);
        for (s, one) in singles.iter().enumerate() {
            for (a, b) in all.slopes(s).iter().zip(one.slopes(0)) {
                assert!(
                    (a - b).abs() <= 1e-12 * (1.0 + b.abs()),
                    "spline {s}: {a} vs {b}"
                );
            }
        }
    }

    /// Parallel tasks cover every spline exactly once.
    #[test]
    fn tasks_cover_all() {
        let offsets: Vec<usize> = (0..=5000).map(|s| s * 7).collect();
        let mut v = vec![0u8; 5000 * 7 * 2];
        let tasks = split_runs(&mut v, &offsets, 2);
        let mut next = 0;
        for (r, slice) in tasks {
            assert_eq!(r.start, next);
            assert_eq!(slice.len(), (offsets[r.end] - offsets[r.start]) * 2);
            next = r.end;
        }
        assert_eq!(next, 5000);
    }
}
