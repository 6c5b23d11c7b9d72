//! Test-only CPU twin of `shaders/eval.wgsl`'s `eval` kernel (tiles), in the manner of
//! vello's `cpu/` shaders: the same names, reading the node and segment tables that
//! [`pack`] makes for each chunk of [`plan`], with the same index arithmetic and the same
//! f32 operations in the same order. It checks packing, chunking and the kernel's indexing
//! without a GPU, against `cpu::evaluate`, bit for bit.

use super::layout::{Chunk, LAST_SEGMENT, SegmentEntry, node_fields, node_floats, pack};
use super::plan::{Budget, plan};
use crate::curves::Curves;
use crate::sampling::{Derivatives, Layout, Sampling};

/// A segment as the kernel's `segment(g)` builds it.
struct Segment<const D: usize> {
    p0: [f32; D],
    dp: [f32; D],
    d0: [f32; D],
    d1: [f32; D],
    inv_h: f32,
    first: usize,
    last: bool,
}

/// `node_point(n)`, `node_slope(n)` and `node_step(n)` out of the node's records.
fn node<const D: usize>(nodes: &[f32], n: usize) -> [[f32; D]; 3] {
    let stride = node_floats(D);
    let r = &nodes[n * stride..(n + 1) * stride];
    node_fields(D).map(|at| std::array::from_fn(|c| r[at + c]))
}

/// `segment(g)`: `first = g·S + (n − g)`, every finished spline having added one sample.
fn segment<const D: usize>(
    nodes: &[f32],
    segments: &[SegmentEntry],
    g: usize,
    per: usize,
) -> Segment<D> {
    let entry = segments[g];
    let n = (entry[0] & !LAST_SEGMENT) as usize;
    let h = f32::from_bits(entry[1]);
    let [a, am, step] = node::<D>(nodes, n);
    let [_, bm, _] = node::<D>(nodes, n + 1);
    Segment {
        p0: a,
        dp: step,
        d0: std::array::from_fn(|c| h * am[c]),
        d1: std::array::from_fn(|c| h * bm[c]),
        inv_h: 1.0 / h,
        first: g * per + (n - g),
        last: entry[0] & LAST_SEGMENT != 0,
    }
}

/// `bases(u)` and `bases_d1(u)` in f32, factored as in the kernel.
fn bases(u: f32) -> [f32; 4] {
    let v = u - 1.0;
    let uv = u * v;
    let h3 = u * u * (3.0 - 2.0 * u);
    [1.0 - h3, uv * v, uv * u, h3]
}

fn bases_d1(u: f32) -> [f32; 4] {
    let h3 = 6.0 * u * (1.0 - u);
    [-h3, (u - 1.0) * (3.0 * u - 1.0), u * (3.0 * u - 2.0), h3]
}

fn bases_d2(u: f32) -> [f32; 4] {
    let h3 = 6.0 - 12.0 * u;
    [-h3, 6.0 * u - 4.0, 6.0 * u - 2.0, h3]
}

/// `hermite(w, s)` and `hermite_d1(dw, s)`.
fn hermite<const D: usize>(w: [f32; 4], s: &Segment<D>) -> [f32; D] {
    std::array::from_fn(|c| s.p0[c] + w[3] * s.dp[c] + w[1] * s.d0[c] + w[2] * s.d1[c])
}

fn hermite_d1<const D: usize>(dw: [f32; 4], s: &Segment<D>) -> [f32; D] {
    std::array::from_fn(|c| (dw[3] * s.dp[c] + dw[1] * s.d0[c] + dw[2] * s.d1[c]) * s.inv_h)
}

fn hermite_d2<const D: usize>(ddw: [f32; 4], s: &Segment<D>) -> [f32; D] {
    std::array::from_fn(|c| {
        (ddw[3] * s.dp[c] + ddw[1] * s.d0[c] + ddw[2] * s.d1[c]) * s.inv_h * s.inv_h
    })
}

/// The kernel's three outputs for one chunk.
struct Outputs<'a, const D: usize> {
    points: &'a mut [[f32; D]],
    derivatives: &'a mut [[f32; D]],
    second_derivatives: &'a mut [[f32; D]],
}

/// `eval` over one chunk's tables (all derivatives written): every workgroup's tile, its
/// samples from the basis table, then the final knot of each spline ending here (bases
/// computed at u = 1).
fn eval<const D: usize>(
    per: usize,
    nodes: &[f32],
    segments: &[SegmentEntry],
    table: &[[f32; 12]],
    out: Outputs<'_, D>,
) {
    for g in 0..segments.len() {
        let s = segment::<D>(nodes, segments, g, per);
        for (j, row) in table.iter().enumerate().take(per) {
            let w = |k: usize| -> [f32; 4] { std::array::from_fn(|i| row[4 * k + i]) };
            out.points[s.first + j] = hermite(w(0), &s);
            out.derivatives[s.first + j] = hermite_d1(w(1), &s);
            out.second_derivatives[s.first + j] = hermite_d2(w(2), &s);
        }
        if s.last {
            out.points[s.first + per] = hermite(bases(1.0), &s);
            out.derivatives[s.first + per] = hermite_d1(bases_d1(1.0), &s);
            out.second_derivatives[s.first + per] = hermite_d2(bases_d2(1.0), &s);
        }
    }
}

/// The whole batch through the twin, chunk by chunk within `budget`: positions, first and
/// second derivatives.
fn run<const D: usize>(curves: &Curves, per: u32, budget: Budget) -> [Vec<f32>; 3] {
    let layout = Layout::new(curves, &Sampling::PerSegment(per), Derivatives::Second).unwrap();
    let table = crate::basis::table(per);
    let mut points = vec![[f32::NAN; D]; layout.len()];
    let mut derivatives = vec![[f32::NAN; D]; layout.len()];
    let mut second = vec![[f32::NAN; D]; layout.len()];
    let chunks: Vec<Chunk> = plan(curves, per as usize, &layout.offsets, budget);
    for c in &chunks {
        let mut nodes = vec![0.0; c.nodes.len() * node_floats(D)];
        let mut segments = vec![[0; 2]; c.segments];
        pack(curves, c, &mut nodes, &mut segments);
        let out = Outputs {
            points: &mut points[c.samples.clone()],
            derivatives: &mut derivatives[c.samples.clone()],
            second_derivatives: &mut second[c.samples.clone()],
        };
        eval::<D>(per as usize, &nodes, &segments, &table, out);
    }
    [points, derivatives, second].map(|v| v.into_iter().flatten().collect())
}

#[test]
fn twin_over_packed_tables_matches_cpu_evaluate_bit_for_bit() {
    for dim in 1..=4 {
        let curves = crate::solve(crate::testing::random::mixed(dim, 60, 40 + dim as u64));
        for per in [1, 2, 5, 7, 64] {
            let want =
                crate::cpu::evaluate(&curves, &Sampling::PerSegment(per), Derivatives::Second)
                    .unwrap();
            // Chunks of one segment, a few, and the whole batch at once.
            for cap in [per as usize + 1, 3 * per as usize + 7, usize::MAX / 4] {
                let budget = Budget {
                    samples: cap,
                    nodes: cap,
                    segments: cap,
                    queries: cap,
                };
                let [points, derivatives, second] =
                    crate::with_dim!(dim, D => run::<D>(&curves, per, budget));
                let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                let what = format!("dim {dim}, S = {per}, chunk budget {cap}");
                assert!(bits(&points) == bits(&want.points), "{what}: positions");
                assert!(
                    bits(&derivatives) == bits(want.derivatives.as_deref().unwrap()),
                    "{what}: derivatives"
                );
                assert!(
                    bits(&second) == bits(want.second_derivatives.as_deref().unwrap()),
                    "{what}: second derivatives"
                );
            }
        }
    }
}
