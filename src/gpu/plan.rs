//! Chunk planning, pure and testable without a GPU: how many samples, nodes and segments
//! one dispatch may hold on a device ([`Budget`]), and the batch cut into [`Chunk`]s that
//! respect it ([`plan`]).

use super::layout::{AtChunk, Chunk, Query, RUN, SegmentEntry, TILE, node_floats, query_entries};
use crate::curves::Curves;
use crate::error::{Error, Result};

/// What one chunk may hold on a device: its output, node table and segment table must
/// each fit one storage binding, and its workgroups one dispatch dimension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Budget {
    /// Samples (positions of `dim` f32; derivatives take the same again).
    pub samples: usize,
    /// Nodes in the node table.
    pub nodes: usize,
    /// Segments in the segment table (and so `TILE` times the workgroups).
    pub segments: usize,
    /// Entries of the `at` kernel's query table (8 bytes each): one per query (one
    /// invocation each), two per run of a spline's queries.
    pub queries: usize,
}

impl Budget {
    /// The budget for `dim`-D points at `per` samples per segment on a device with
    /// `limits`, its bindings capped at `max_chunk_bytes` when given. Refused when not
    /// even one segment (with its spline's final sample) would fit.
    pub fn for_limits(
        limits: &wgpu::Limits,
        max_chunk_bytes: Option<u64>,
        dim: usize,
        per: u32,
    ) -> Result<Self> {
        let device = limits
            .max_storage_buffer_binding_size
            .min(limits.max_buffer_size)
            .min(u64::from(u32::MAX));
        let binding = device.min(max_chunk_bytes.unwrap_or(u64::MAX));
        let samples = (binding / (4 * dim as u64)) as usize;
        let nodes = (binding / (4 * node_floats(dim) as u64)) as usize;
        let workgroups = u64::from(limits.max_compute_workgroups_per_dimension);
        let entry = size_of::<SegmentEntry>() as u64;
        let segments = (workgroups * u64::from(TILE)).min(binding / entry) as usize;
        if per as usize + 1 > samples || nodes < 2 || segments < 1 || table_bytes(per) > device {
            return Err(Error::Invalid(format!(
                "{per} samples per segment do not fit one GPU chunk of {binding} bytes"
            )));
        }
        let queries = samples
            .min(segments)
            .min((binding / size_of::<Query>() as u64) as usize);
        Ok(Budget {
            samples,
            nodes,
            segments,
            queries,
        })
    }
}

/// Bytes of the basis table for S samples per segment: three vec4 per parameter `j / S`,
/// `j = 0..=S` (the bases, their first and second derivatives).
pub fn table_bytes(samples_per_segment: u32) -> u64 {
    (u64::from(samples_per_segment) + 1) * 48
}

/// Splits the batch (sampled at `per` samples per segment, spline `s`'s samples starting
/// at `offsets[s]`) into chunks within `budget`, splitting inside splines where needed.
/// Every chunk holds at least one segment ([`Budget::for_limits`] makes sure one fits).
pub fn plan(curves: &Curves, per: usize, offsets: &[usize], budget: Budget) -> Vec<Chunk> {
    let (max_samples, max_nodes, max_segments) = (budget.samples, budget.nodes, budget.segments);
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

/// Cuts evaluation at given parameters (spline `s`'s starting at `offsets[s]`) into chunks
/// within `budget`: whole splines' nodes with their queries, a spline with more queries
/// than one chunk holds split over several (each with all its nodes), splines without
/// parameters skipped. Refused when one spline's nodes exceed a chunk's.
pub fn plan_at(curves: &Curves, offsets: &[usize], budget: Budget) -> Result<Vec<AtChunk>> {
    // The most of `want` queries of a spline new to chunk `c` that it can take (in runs
    // of RUN) within the budget's query table entries: entries grow with the queries
    // taken, so the largest that fits is found by bisection.
    let room = |c: &AtChunk, want: usize| {
        let fits = |take: usize| {
            query_entries(c.samples.len() + take, c.runs + take.div_ceil(RUN)) <= budget.queries
        };
        let (mut lo, mut hi) = (0, want);
        while lo < hi {
            let mid = lo + (hi - lo).div_ceil(2);
            if fits(mid) {
                lo = mid;
            } else {
                hi = mid - 1;
            }
        }
        lo
    };
    let empty = AtChunk {
        splines: 0..0,
        samples: 0..0,
        nodes: 0..0,
        runs: 0,
    };
    if room(&empty, 1) == 0 {
        return Err(Error::Invalid(format!(
            "one query does not fit one GPU chunk ({} query table entries)",
            budget.queries
        )));
    }
    let mut chunks = Vec::new();
    let mut current: Option<AtChunk> = None;
    for s in 0..curves.len() {
        let nodes = curves.node_offsets[s]..curves.node_offsets[s + 1];
        if nodes.len() > budget.nodes {
            return Err(Error::Invalid(format!(
                "spline {s}: its {} points do not fit one GPU chunk ({} nodes)",
                nodes.len(),
                budget.nodes
            )));
        }
        let mut next = offsets[s];
        while next < offsets[s + 1] {
            if let Some(c) = &current {
                let more_nodes = nodes.end - c.nodes.end;
                if room(c, 1) == 0 || c.nodes.len() + more_nodes > budget.nodes {
                    chunks.extend(current.take());
                }
            }
            let c = current.get_or_insert(AtChunk {
                splines: s..s,
                samples: next..next,
                nodes: nodes.start..nodes.start,
                runs: 0,
            });
            c.splines.end = s + 1;
            c.nodes.end = nodes.end;
            // A spline's queries in a chunk are one take, cut into runs of RUN (as
            // `pack_at` cuts them): a take cut short by the budget ends the chunk.
            let want = offsets[s + 1] - next;
            let take = room(c, want);
            c.samples.end += take;
            c.runs += take.div_ceil(RUN);
            next += take;
            if take < want {
                chunks.extend(current.take());
            }
        }
    }
    chunks.extend(current);
    Ok(chunks)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gpu::layout::{LAST_SEGMENT, pack};
    use crate::sampling::{Derivatives, Layout, Sampling};

    /// Chunks tile the batch exactly: segments, nodes and samples, at any budget.
    #[test]
    fn chunks_tile_the_batch() {
        let curves = crate::solve(crate::testing::random::mixed(2, 50, 3));
        let per = 5;
        let layout = Layout::new(&curves, &Sampling::PerSegment(per), Derivatives::None).unwrap();
        let offsets = &layout.offsets;
        for b in [
            per as usize + 1,
            per as usize + 2,
            3 * per as usize,
            64,
            1000,
            usize::MAX / 2,
        ] {
            let budget = Budget {
                samples: b,
                nodes: b,
                segments: b,
                queries: b,
            };
            let chunks = plan(&curves, per as usize, offsets, budget);
            let (mut segments, mut sample) = (0, 0);
            for c in &chunks {
                assert_eq!(c.samples.start, sample);
                assert!(c.samples.len() <= b && c.nodes.len() <= b && c.segments <= b);
                assert_eq!(c.nodes.len(), c.segments + splines_touched(&curves, c));
                sample = c.samples.end;
                segments += c.segments;
            }
            assert_eq!(sample, layout.len());
            assert_eq!(segments, curves.total_segments());
        }
    }

    /// Splines with a segment in the chunk (each brings one node more than segments).
    fn splines_touched(curves: &Curves, c: &Chunk) -> usize {
        let mut nodes = vec![0.0; c.nodes.len() * node_floats(curves.dim())];
        let mut segments = vec![[0; 2]; c.segments];
        pack(curves, c, &mut nodes, &mut segments);
        let ends = segments.iter().filter(|s| s[0] & LAST_SEGMENT != 0).count();
        let open_tail = usize::from(segments.last().is_some_and(|s| s[0] & LAST_SEGMENT == 0));
        ends + open_tail
    }

    /// `at` chunks cover every query once, in order, within the budget, with the nodes of
    /// every spline whose queries they hold.
    #[test]
    fn at_chunks_cover_every_query() {
        let curves = crate::solve(crate::testing::random::mixed(2, 40, 8));
        let counts: Vec<usize> = (0..curves.len()).map(|s| (s * 7) % 23).collect();
        let mut offsets = vec![0];
        for c in &counts {
            offsets.push(offsets[offsets.len() - 1] + c);
        }
        let most_nodes = (0..curves.len())
            .map(|s| curves.segments(s) + 1)
            .max()
            .unwrap();
        for (q, n) in [
            (4, most_nodes),
            (5, most_nodes + 3),
            (64, 200),
            (usize::MAX, usize::MAX),
        ] {
            let budget = Budget {
                samples: q,
                nodes: n,
                segments: q,
                queries: q,
            };
            let chunks = plan_at(&curves, &offsets, budget).unwrap();
            let mut next = 0;
            for c in &chunks {
                assert_eq!(c.samples.start, next);
                assert!(!c.samples.is_empty() && c.nodes.len() <= n);
                assert!(
                    query_entries(c.samples.len(), c.runs) <= q,
                    "query table entries"
                );
                for i in c.samples.clone() {
                    let s = offsets.partition_point(|&o| o <= i) - 1;
                    assert!(c.splines.contains(&s));
                    let own = curves.node_offsets()[s]..curves.node_offsets()[s + 1];
                    assert!(c.nodes.start <= own.start && own.end <= c.nodes.end);
                }
                next = c.samples.end;
            }
            assert_eq!(next, *offsets.last().unwrap());
        }
        let tight = Budget {
            samples: 9,
            nodes: most_nodes - 1,
            segments: 9,
            queries: 9,
        };
        assert!(plan_at(&curves, &offsets, tight).is_err());
        let no_room = Budget {
            samples: 9,
            nodes: most_nodes,
            segments: 9,
            queries: 3,
        };
        assert!(plan_at(&curves, &offsets, no_room).is_err());
    }

    /// Every `at` chunk fits its query table and counts its runs as `pack_at` cuts them
    /// (per spline, RUN queries a run), on budgets where a run or a block index entry
    /// tips the table over: a take cut short ends its chunk instead of leaving room for
    /// nothing, or for a second take of the same spline.
    #[test]
    fn at_chunks_count_runs_as_packing_does() {
        let curves = crate::solve(crate::testing::random::mixed(2, 3, 4));
        for (counts, budgets) in [
            (vec![63, 3, 0], vec![4, 5, 6, 7, 69, 70, 71, 200]),
            (vec![99_903, 3, 17], vec![100_883, 100_884, 4096]),
            (
                vec![400_000, 1, 2049],
                vec![131_072, 65_536, 87_381, 262_144, 11_349],
            ),
        ] {
            let mut offsets = vec![0];
            for c in &counts {
                offsets.push(offsets[offsets.len() - 1] + c);
            }
            for q in budgets {
                let budget = Budget {
                    samples: usize::MAX,
                    nodes: usize::MAX,
                    segments: usize::MAX,
                    queries: q,
                };
                let chunks = plan_at(&curves, &offsets, budget).unwrap();
                let mut next = 0;
                for c in &chunks {
                    assert_eq!(c.samples.start, next, "{counts:?} at {q}");
                    assert!(!c.samples.is_empty());
                    assert!(query_entries(c.samples.len(), c.runs) <= q, "{c:?} at {q}");
                    let runs: usize = c
                        .splines
                        .clone()
                        .map(|s| {
                            let own =
                                offsets[s].max(c.samples.start)..offsets[s + 1].min(c.samples.end);
                            own.len().div_ceil(RUN)
                        })
                        .sum();
                    assert_eq!(c.runs, runs, "{c:?} at {q}");
                    next = c.samples.end;
                }
                assert_eq!(next, *offsets.last().unwrap(), "{counts:?} at {q}");
            }
        }
    }

    /// lavapipe's limits give its 128 MiB binding and 65 535 workgroups; a cap below one
    /// segment's samples is refused, and so is an S whose table would not fit.
    #[test]
    fn budgets_follow_the_limits() {
        let limits = wgpu::Limits {
            max_storage_buffer_binding_size: 128 << 20,
            max_buffer_size: 1 << 40,
            max_compute_workgroups_per_dimension: 65_535,
            ..wgpu::Limits::default()
        };
        let b = Budget::for_limits(&limits, None, 2, 32).unwrap();
        assert_eq!(b.samples, (128 << 20) / 8);
        assert_eq!(
            b.nodes,
            (128 << 20) / 32,
            "two vec4 records a node for dim 2"
        );
        assert_eq!(b.segments, 65_535 * TILE as usize);
        let capped = Budget::for_limits(&limits, Some(4096), 3, 32).unwrap();
        assert_eq!(capped.samples, 4096 / 12);
        assert!(Budget::for_limits(&limits, Some(32 * 8), 2, 32).is_err());
        assert!(Budget::for_limits(&limits, Some(33 * 8), 2, 32).is_ok());
        assert!(Budget::for_limits(&limits, None, 2, u32::MAX).is_err());
    }
}
