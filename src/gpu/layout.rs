//! What the CPU hands the kernels: the Pod twins of `shaders/eval.wgsl`'s and
//! `shaders/at.wgsl`'s structs and tables, the
//! [`Chunk`] one dispatch covers, and the packing of a chunk's control data into its
//! node and segment tables.

use bytemuck::{Pod, Zeroable};

use crate::curves::Curves;
use crate::sampling::{Extrapolate, Parameters};

/// Per-dispatch parameters of the per-segment kernels: twin of `Params` in
/// `shaders/eval.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct EvalParams {
    /// Segments in this chunk.
    pub segments: u32,
    /// Padding to the 16-byte size of a WGSL uniform struct.
    pub pad: [u32; 3],
}
const _: () = assert!(size_of::<EvalParams>() == 16);

/// Per-dispatch parameters of the kernels at given parameters: twin of `Params` in
/// `shaders/at.wgsl`. The same binding as [`EvalParams`].
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct AtParams {
    /// Queries (parameters) in this chunk.
    pub queries: u32,
    /// Runs of at most [`RUN`] queries of one spline (`at_lanes` takes one a invocation).
    pub runs: u32,
    /// Padding to 16 bytes.
    pub pad: [u32; 2],
}
const _: () = assert!(size_of::<AtParams>() == size_of::<EvalParams>());

/// Segments per workgroup (the kernel's `TILE`, also its workgroup size).
pub const TILE: u32 = 64;

/// Marks a spline's last segment in the segment table (the kernel's `LAST_SEGMENT`).
pub const LAST_SEGMENT: u32 = 0x8000_0000;

/// vec4 records per node in the node table, holding its point, its slope and its step
/// `p_{k+1} − p_k` to the next node (formed in f64, then rounded, so that close points far
/// from zero keep their difference): one vec4 (p, step, m, 0) for dim 1, two (p.xy, m.xy),
/// (step.xy, 0, 0) for dim 2, three (p), (m), (step) for dim 3 and 4 (llvmpipe pays per
/// vector load, not per component).
pub fn node_vec4s(dim: usize) -> usize {
    match dim {
        1 => 1,
        2 => 2,
        _ => 3,
    }
}

/// f32 values per node in the node table.
pub fn node_floats(dim: usize) -> usize {
    4 * node_vec4s(dim)
}

/// Where a node's point, slope and step start in its record (in f32s).
pub fn node_fields(dim: usize) -> [usize; 3] {
    match dim {
        1 => [0, 2, 1],
        2 => [0, 2, 4],
        _ => [0, 4, 8],
    }
}

/// One segment in the segment table: its first node, local to the chunk (`| LAST_SEGMENT`
/// for a spline's last segment), and the bits of its f32 knot gap `h`.
pub type SegmentEntry = [u32; 2];

/// A contiguous run of segments evaluated by one dispatch. It may start or end inside a
/// spline; its samples and nodes are contiguous ranges of the batch's.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Chunk {
    /// First spline touched and the segment within it where the chunk starts.
    pub start: (usize, usize),
    /// Global node range (including the end node of the last segment).
    pub nodes: std::ops::Range<usize>,
    /// Global sample range.
    pub samples: std::ops::Range<usize>,
    /// Number of segments.
    pub segments: usize,
}

/// Packs a chunk: `nodes` gets [`node_floats`] f32 per node, `segments` one
/// [`SegmentEntry`] per segment.
pub fn pack(curves: &Curves, chunk: &Chunk, nodes: &mut [f32], segments: &mut [SegmentEntry]) {
    let dim = curves.dim;
    assert_eq!(
        nodes.len(),
        chunk.nodes.len() * node_floats(dim),
        "node table sized for the chunk"
    );
    assert_eq!(
        segments.len(),
        chunk.segments,
        "segment table sized for the chunk"
    );
    rayon::join(
        || crate::with_dim!(dim, D => pack_nodes::<D>(curves, chunk.nodes.start, nodes)),
        || pack_segments(curves, chunk, segments),
    );
}

/// One entry of the `at` kernel's query table, 8 bytes: a query is the bits of its
/// parameter as an f32 pair (`hi`, the rounded value, and `lo`, the rest), or [`OUTSIDE`];
/// after the queries, each run of a spline's queries takes two entries, (its first query,
/// its query count) and (its spline's first node, that spline's node count); then the
/// block index, two `u32` an entry: per block of [`TILE`] queries the run of its first,
/// then the last run (so that a query finds its run between two of them). A query carries
/// nothing of its spline, so that on a device whose memory is the bound it reads no more
/// than it writes. Twin of the table in `shaders/at.wgsl`.
pub type Query = [u32; 2];

/// Entries of the query table for `queries` queries in `runs` runs.
pub fn query_entries(queries: usize, runs: usize) -> usize {
    queries + 2 * runs + (queries.div_ceil(TILE as usize) + 1).div_ceil(2)
}

/// The most queries one invocation of `at_lanes` walks: llvmpipe ends an invocation's loops
/// once 65 535 iterations have passed in them all, and each query may take a binary search
/// of up to 32 steps besides its own (1024 · 33 < 65 535).
pub const RUN: usize = 1024;

/// A query outside its spline's knots under `Extrapolate::Nan`: a NaN's bits for both
/// halves (a parameter itself is never NaN).
pub const OUTSIDE: Query = [u32::MAX, u32::MAX];

/// A knot as an f32 pair, `hi + lo` its f64 value to about 2^-48 relative: the `at` kernel
/// compares and subtracts knots and parameters in this form, so that a parameter far from
/// zero still finds its segment and its `u` accurately.
pub type Knot = [f32; 2];

/// `v` as a [`Knot`] pair.
pub fn split(v: f64) -> Knot {
    let hi = v as f32;
    [hi, (v - f64::from(hi)) as f32]
}

/// Whole splines (or a run of one spline's parameters) evaluated at their given
/// parameters by one dispatch of the `at` kernel.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AtChunk {
    /// Splines touched.
    pub splines: std::ops::Range<usize>,
    /// Global range of the queries (the parameters, and so the samples).
    pub samples: std::ops::Range<usize>,
    /// Global node range of those splines.
    pub nodes: std::ops::Range<usize>,
    /// Runs of queries of one spline (what one invocation of `at_lanes` walks).
    pub runs: usize,
}

/// Packs an `at` chunk: the node table as for [`pack`], one [`Knot`] per node, one
/// [`Query`] per parameter, placed in the knot range (wrapped, clamped) in f64 first, and
/// after them two entries per spline's run of queries: (its first query, its query
/// count), (its spline's first node, that spline's node count), at most [`RUN`] queries
/// a run; then the block index ([`Query`]).
pub fn pack_at(
    curves: &Curves,
    parameters: &Parameters,
    extrapolate: Extrapolate,
    chunk: &AtChunk,
    nodes: &mut [f32],
    knots: &mut [Knot],
    queries: &mut [Query],
) {
    use rayon::prelude::*;
    let dim = curves.dim;
    assert_eq!(
        nodes.len(),
        chunk.nodes.len() * node_floats(dim),
        "node table"
    );
    assert_eq!(knots.len(), chunk.nodes.len(), "knot table");
    assert_eq!(
        queries.len(),
        query_entries(chunk.samples.len(), chunk.runs),
        "query table"
    );
    let (queries, rest) = queries.split_at_mut(chunk.samples.len());
    let (runs, blocks) = rest.split_at_mut(2 * chunk.runs);
    crate::with_dim!(dim, D => pack_nodes::<D>(curves, chunk.nodes.start, nodes));
    for (k, x) in knots.iter_mut().zip(&curves.knots[chunk.nodes.clone()]) {
        *k = split(*x);
    }
    let offsets = parameters.offsets();
    queries
        .par_chunks_mut(NODES_PER_TASK)
        .enumerate()
        .for_each(|(task, out)| {
            let start = chunk.samples.start + task * NODES_PER_TASK;
            let mut s = offsets.partition_point(|&o| o <= start) - 1;
            for (i, q) in (start..).zip(out) {
                while i >= offsets[s + 1] {
                    s += 1;
                }
                let x = curves.knots(s);
                *q = match extrapolate.place(x, curves.is_closed(s), parameters.values()[i]) {
                    Some(t) => split(t).map(f32::to_bits),
                    None => OUTSIDE,
                };
            }
        });
    let mut r = 0;
    for s in chunk.splines.clone() {
        let q = offsets[s].max(chunk.samples.start)..offsets[s + 1].min(chunk.samples.end);
        if q.is_empty() {
            continue;
        }
        let first = (curves.node_offsets[s] - chunk.nodes.start) as u32;
        let count = (curves.node_offsets[s + 1] - curves.node_offsets[s]) as u32;
        for start in q.clone().step_by(RUN) {
            let len = RUN.min(q.end - start);
            runs[2 * r] = [(start - chunk.samples.start) as u32, len as u32];
            runs[2 * r + 1] = [first, count];
            r += 1;
        }
    }
    assert_eq!(
        2 * r,
        runs.len(),
        "one run per spline with queries in the chunk"
    );
    // The block index: the run of each block's first query, then the last run.
    let index: &mut [u32] = bytemuck::cast_slice_mut(blocks);
    index.fill(0);
    let tile = TILE as usize;
    let blocks = queries.len().div_ceil(tile);
    let mut run = 0;
    for (b, entry) in index[..blocks].iter_mut().enumerate() {
        while run + 1 < r && runs[2 * (run + 1)][0] as usize <= b * tile {
            run += 1;
        }
        *entry = run as u32;
    }
    index[blocks] = r.saturating_sub(1) as u32;
}

/// Nodes packed by one parallel task.
const NODES_PER_TASK: usize = 1 << 13;

/// The node table from node `first` on: point, slope and step to the next node in f32
/// ([`node_fields`]), zero-padded to the record. A spline's last node has no next one in
/// its spline; its step (to whatever follows, or zero) is never read.
fn pack_nodes<const D: usize>(curves: &Curves, first: usize, nodes: &mut [f32]) {
    use rayon::prelude::*;
    let stride = node_floats(D);
    let [at_p, at_m, at_step] = node_fields(D);
    let all: &[[f64; D]] = bytemuck::cast_slice(&curves.points);
    nodes
        .par_chunks_mut(stride * NODES_PER_TASK)
        .enumerate()
        .for_each(|(task, out)| {
            let start = first + task * NODES_PER_TASK;
            let end = start + out.len() / stride;
            let m: &[[f64; D]] = bytemuck::cast_slice(&curves.slopes[start * D..end * D]);
            for ((node, g), m) in out.chunks_exact_mut(stride).zip(start..end).zip(m) {
                node.fill(0.0);
                let (p, next) = (all[g], all.get(g + 1).unwrap_or(&all[g]));
                for c in 0..D {
                    node[at_p + c] = p[c] as f32;
                    node[at_m + c] = m[c] as f32;
                    node[at_step + c] = (next[c] - p[c]) as f32;
                }
            }
        });
}

/// The segment table: each segment's first node, local to the chunk, `| LAST_SEGMENT`
/// for a spline's last segment, and its knot gap.
fn pack_segments(curves: &Curves, chunk: &Chunk, segments: &mut [SegmentEntry]) {
    use rayon::prelude::*;
    // Where each touched spline's run of segments starts in the table.
    let (first, k0) = chunk.start;
    let mut runs = vec![0];
    let mut s = first;
    while *runs.last().expect("non-empty") < chunk.segments {
        let left = curves.segments(s) - if s == first { k0 } else { 0 };
        runs.push((runs[runs.len() - 1] + left).min(chunk.segments));
        s += 1;
    }
    let tasks = crate::solve::split_runs(segments, &runs, 1);
    tasks.into_par_iter().for_each(|(splines, out)| {
        let mut out = out.iter_mut();
        for r in splines {
            let s = first + r;
            let k_start = if r == 0 { k0 } else { 0 };
            let k_end = k_start + runs[r + 1] - runs[r];
            let global = curves.node_offsets[s] + k_start;
            // The node of segment k_start, local to the chunk.
            let base = global - chunk.nodes.start;
            let last = curves.segments(s) - 1;
            let gaps = curves.knots[global..].windows(2).map(|w| w[1] - w[0]);
            for ((k, entry), h) in (k_start..k_end).zip(&mut out).zip(gaps) {
                let node = base + (k - k_start);
                let flag = if k == last { LAST_SEGMENT } else { 0 };
                *entry = [node as u32 | flag, (h as f32).to_bits()];
            }
        }
    });
}
