//! Test-only CPU twin of `shaders/eval.wgsl`'s `eval` kernel (tiles), in the manner of
//! vello's `cpu/` shaders: the same names, reading the node and segment tables that
//! [`pack`] makes for each chunk of [`plan`], with the same index arithmetic and the same
//! f32 operations in the same order. It checks packing, chunking and the kernel's indexing
//! without a GPU, against `cpu::evaluate`, bit for bit.

use super::layout::{Chunk, LAST_SEGMENT, SegmentEntry, node_floats, pack};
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

/// `node(n)`: a point and a slope out of the node's records.
fn node<const D: usize>(nodes: &[f32], n: usize) -> ([f32; D], [f32; D]) {
    let stride = node_floats(D);
    let r = &nodes[n * stride..(n + 1) * stride];
    let slope = stride / 2;
    (
        std::array::from_fn(|c| r[c]),
        std::array::from_fn(|c| r[slope + c]),
    )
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
    let (a, am) = node::<D>(nodes, n);
    let (b, bm) = node::<D>(nodes, n + 1);
    Segment {
        p0: a,
        dp: std::array::from_fn(|c| b[c] - a[c]),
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

/// `hermite(w, s)` and `hermite_d1(dw, s)`.
fn hermite<const D: usize>(w: [f32; 4], s: &Segment<D>) -> [f32; D] {
    std::array::from_fn(|c| s.p0[c] + w[3] * s.dp[c] + w[1] * s.d0[c] + w[2] * s.d1[c])
}

fn hermite_d1<const D: usize>(dw: [f32; 4], s: &Segment<D>) -> [f32; D] {
    std::array::from_fn(|c| (dw[3] * s.dp[c] + dw[1] * s.d0[c] + dw[2] * s.d1[c]) * s.inv_h)
}

/// `eval` over one chunk's tables: every workgroup's tile, its samples from the basis
/// table, then the final knot of each spline ending here (bases computed at u = 1).
#[expect(
    clippy::too_many_arguments,
    reason = "the kernel's bindings, one by one"
)]
fn eval<const D: usize>(
    segments_in_chunk: usize,
    per: usize,
    nodes: &[f32],
    segments: &[SegmentEntry],
    table: &[[f32; 8]],
    points: &mut [[f32; D]],
    derivatives: &mut [[f32; D]],
    with_derivatives: bool,
) {
    for g in 0..segments_in_chunk {
        let s = segment::<D>(nodes, segments, g, per);
        for (j, row) in table.iter().enumerate().take(per) {
            let w: [f32; 4] = std::array::from_fn(|i| row[i]);
            let dw: [f32; 4] = std::array::from_fn(|i| row[4 + i]);
            points[s.first + j] = hermite(w, &s);
            if with_derivatives {
                derivatives[s.first + j] = hermite_d1(dw, &s);
            }
        }
        if s.last {
            points[s.first + per] = hermite(bases(1.0), &s);
            if with_derivatives {
                derivatives[s.first + per] = hermite_d1(bases_d1(1.0), &s);
            }
        }
    }
}

/// The whole batch through the twin, chunk by chunk within `budget`.
fn run<const D: usize>(curves: &Curves, per: u32, budget: Budget) -> (Vec<f32>, Vec<f32>) {
    let layout = Layout::new(curves, &Sampling::PerSegment(per), Derivatives::First).unwrap();
    let table = crate::basis::table(per);
    let mut points = vec![[f32::NAN; D]; layout.len()];
    let mut derivatives = vec![[f32::NAN; D]; layout.len()];
    let chunks: Vec<Chunk> = plan(curves, per as usize, &layout.offsets, budget);
    for c in &chunks {
        let mut nodes = vec![0.0; c.nodes.len() * node_floats(D)];
        let mut segments = vec![[0; 2]; c.segments];
        pack(curves, c, &mut nodes, &mut segments);
        eval::<D>(
            c.segments,
            per as usize,
            &nodes,
            &segments,
            &table,
            &mut points[c.samples.clone()],
            &mut derivatives[c.samples.clone()],
            true,
        );
    }
    (
        points.into_iter().flatten().collect(),
        derivatives.into_iter().flatten().collect(),
    )
}

#[test]
fn twin_over_packed_tables_matches_cpu_evaluate_bit_for_bit() {
    for dim in 1..=4 {
        let curves = crate::solve(crate::random::mixed(dim, 60, 40 + dim as u64));
        for per in [1, 2, 5, 7, 64] {
            let want =
                crate::cpu::evaluate(&curves, &Sampling::PerSegment(per), Derivatives::First)
                    .unwrap();
            // Chunks of one segment, a few, and the whole batch at once.
            for cap in [per as usize + 1, 3 * per as usize + 7, usize::MAX / 4] {
                let budget = Budget {
                    samples: cap,
                    nodes: cap,
                    segments: cap,
                };
                let (points, derivatives) =
                    crate::with_dim!(dim, D => run::<D>(&curves, per, budget));
                let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                let what = format!("dim {dim}, S = {per}, chunk budget {cap}");
                assert!(bits(&points) == bits(&want.points), "{what}: positions");
                assert!(
                    bits(&derivatives) == bits(want.derivatives.as_deref().unwrap()),
                    "{what}: derivatives"
                );
            }
        }
    }
}
