//! What the CPU hands the kernel: the Pod twins of `shaders/eval.wgsl`'s structs and the
//! packing of a chunk's control data into its storage buffers.

use bytemuck::{Pod, Zeroable};

use crate::curves::Curves;

/// Per-dispatch parameters. Twin of `Params` in `shaders/eval.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct Params {
    /// Segments in this chunk.
    pub segments: u32,
    /// Padding to the 16-byte size of a WGSL uniform struct.
    pub _pad: [u32; 3],
}
const _: () = assert!(
    size_of::<Params>() == 16,
    "Params must match the WGSL struct"
);

/// Segments per workgroup (the kernel's `TILE`, also its workgroup size).
pub const TILE: u32 = 64;

/// Marks a spline's last segment in the segment table (the kernel's `LAST_SEGMENT`).
pub const LAST_SEGMENT: u32 = 0x8000_0000;

/// vec4 records per node in the node table: one (point in `.xy`, slope in `.zw`) for
/// dim 1 and 2, two (point, slope) for dim 3 and 4, so that the kernel reads a node in one
/// or two vector loads (llvmpipe pays per load, not per component).
pub fn node_vec4s(dim: usize) -> usize {
    if dim <= 2 { 1 } else { 2 }
}

/// f32 values per node in the node table.
pub fn node_floats(dim: usize) -> usize {
    4 * node_vec4s(dim)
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

/// Splits the batch into chunks that respect the per-chunk budgets (samples, nodes and
/// segments). Every chunk holds at least one segment when `max_samples > S`.
pub fn plan(
    curves: &Curves,
    samples_per_segment: usize,
    offsets: &[usize],
    max_samples: usize,
    max_nodes: usize,
    max_segments: usize,
) -> Vec<Chunk> {
    let per = samples_per_segment;
    let mut chunks = Vec::new();
    let (mut s, mut k) = (0, 0);
    while s < curves.len() {
        let start = (s, k);
        let first_node = curves.node_offsets[s] + k;
        let first_sample = offsets[s] + k * per;
        let (mut samples, mut nodes, mut segments) = (0, 1, 0);
        while s < curves.len() {
            let left = curves.segments(s) - k;
            if samples + left * per < max_samples
                && nodes + left <= max_nodes
                && segments + left <= max_segments
            {
                samples += left * per + 1;
                nodes += left + 1;
                segments += left;
                (s, k) = (s + 1, 0);
                continue;
            }
            // Take what fits of this spline (not its last segment: that one needs the
            // final sample too), then close the chunk.
            let fit = ((max_samples - samples) / per)
                .min(max_nodes.saturating_sub(nodes))
                .min(max_segments - segments)
                .min(left - 1);
            samples += fit * per;
            nodes += fit;
            segments += fit;
            k += fit;
            break;
        }
        // A chunk that ended on a whole spline counted one node too many for the next.
        let node_count = if k == 0 { nodes - 1 } else { nodes };
        assert!(segments > 0, "a chunk budget smaller than one segment");
        chunks.push(Chunk {
            start,
            nodes: first_node..first_node + node_count,
            samples: first_sample..first_sample + samples,
            segments,
        });
    }
    chunks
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

/// Nodes packed by one parallel task.
const NODES_PER_TASK: usize = 1 << 13;

/// The node table from node `first` on: point and slope in f32, zero-padded to the record.
fn pack_nodes<const D: usize>(curves: &Curves, first: usize, nodes: &mut [f32]) {
    use rayon::prelude::*;
    let stride = node_floats(D);
    let slope = stride / 2;
    nodes
        .par_chunks_mut(stride * NODES_PER_TASK)
        .enumerate()
        .for_each(|(task, out)| {
            let start = first + task * NODES_PER_TASK;
            let end = start + out.len() / stride;
            let p: &[[f64; D]] = bytemuck::cast_slice(&curves.points[start * D..end * D]);
            let m: &[[f64; D]] = bytemuck::cast_slice(&curves.slopes[start * D..end * D]);
            for ((node, p), m) in out.chunks_exact_mut(stride).zip(p).zip(m) {
                node.fill(0.0);
                for c in 0..D {
                    node[c] = p[c] as f32;
                    node[slope + c] = m[c] as f32;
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

#[cfg(test)]
mod tests {
    use super::*;

    /// The kernel parses and validates with naga (no GPU needed), and the Rust twins
    /// match its layout.
    #[test]
    fn shader_validates_and_layouts_match() {
        for dim in 1..=4 {
            let module = naga::front::wgsl::parse_str(&crate::gpu::shader(dim))
                .unwrap_or_else(|e| panic!("eval.wgsl for dim {dim}: {e}"));
            naga::valid::Validator::new(
                naga::valid::ValidationFlags::all(),
                naga::valid::Capabilities::default(),
            )
            .validate(&module)
            .unwrap_or_else(|e| panic!("eval.wgsl for dim {dim}: {e:?}"));
        }
        let module = naga::front::wgsl::parse_str(&crate::gpu::shader(2)).unwrap();
        let mut layouter = naga::proc::Layouter::default();
        layouter.update(module.to_ctx()).unwrap();
        let params = module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some("Params"))
            .expect("Params in eval.wgsl");
        assert_eq!(layouter[params.0].size as usize, size_of::<Params>());
        let constant = |name: &str| {
            let (_, c) = module
                .constants
                .iter()
                .find(|(_, c)| c.name.as_deref() == Some(name))
                .unwrap();
            match module.global_expressions[c.init] {
                naga::Expression::Literal(naga::Literal::U32(v)) => v,
                ref e => panic!("{name}: {e:?}"),
            }
        };
        assert_eq!(constant("TILE"), TILE);
        assert_eq!(constant("LAST_SEGMENT"), LAST_SEGMENT);
        for entry in ["eval", "store_only", "eval_lanes", "store_only_lanes"] {
            assert!(
                module.entry_points.iter().any(|e| e.name == entry),
                "{entry}"
            );
        }
    }

    /// Chunks tile the batch exactly: segments, nodes and samples, at any budget.
    #[test]
    fn chunks_tile_the_batch() {
        let curves = crate::solve(crate::random::mixed(2, 50, 3));
        let per = 5;
        let offsets = crate::samples::sample_offsets(&curves, per as u32).unwrap();
        for budget in [per + 1, per + 2, 3 * per, 64, 1000, usize::MAX / 2] {
            let chunks = plan(&curves, per, &offsets, budget, budget, budget);
            let (mut segments, mut sample) = (0, 0);
            for c in &chunks {
                assert_eq!(c.samples.start, sample);
                assert!(
                    c.samples.len() <= budget && c.nodes.len() <= budget && c.segments <= budget
                );
                assert_eq!(c.nodes.len(), c.segments + splines_touched(&curves, c));
                sample = c.samples.end;
                segments += c.segments;
            }
            assert_eq!(sample, *offsets.last().unwrap());
            assert_eq!(segments, curves.total_segments());
        }
    }

    /// Splines with a segment in the chunk (each brings one node more than segments).
    fn splines_touched(curves: &Curves, c: &Chunk) -> usize {
        let mut nodes = vec![0.0; c.nodes.len() * node_floats(curves.dim)];
        let mut segments = vec![[0; 2]; c.segments];
        pack(curves, c, &mut nodes, &mut segments);
        let ends = segments.iter().filter(|s| s[0] & LAST_SEGMENT != 0).count();
        let open_tail = usize::from(segments.last().is_some_and(|s| s[0] & LAST_SEGMENT == 0));
        ends + open_tail
    }
}
