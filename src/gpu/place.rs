//! Sampling within a tolerance on the device (`shaders/place.wgsl`, and the prefix sum of
//! [`super::scan`]).
//! Per chunk of segments: `count` decides how many samples each segment needs (the
//! placement of [`crate::sampling::tolerance`], in f32, against a tolerance a hair under `T`), a
//! parallel prefix sum turns the counts into each segment's first sample, and only those
//! starts (4 bytes a segment) come back; then `place` writes every sample, its local
//! parameter and its derivatives at its place, one window of the chunk's samples at a
//! time, each window sized to the device's bindings, and each read back once.
//!
//! The layout (and its f64 parameters `t = x_k + u h`, from the `u` the device used) is
//! known only when every sample has been placed, so this path holds its output in memory
//! before handing it to the sink in one chunk.

use std::sync::Arc;
use web_time::Instant;

use rayon::prelude::*;

use super::buffers::buffer;
use super::device::Device;
use super::layout::{Chunk, SegmentEntry, TILE, node_floats, pack};
use super::pipelines::{Pipelines, dispatch};
use super::plan::{Budget, plan};
use super::scan::{Scan, ScanBuffers};
use super::stream::Timings;
use crate::curves::Curves;
use crate::error::{Error, Result, shortest};
use crate::samples::{ChunkOut, Sink};
use crate::sampling::tolerance::{Local, Placement, checked_against, too_many, validate};
use crate::sampling::{Derivatives, Layout, Parameters, Sampling};

/// Twin of `Params` in `shaders/place.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
struct PlaceParams {
    segments: u32,
    first: u32,
    count: u32,
    tolerance: f32,
}

/// The device buffers of a call, sized for its largest chunk.
struct Buffers {
    params: wgpu::Buffer,
    nodes: wgpu::Buffer,
    segments: wgpu::Buffer,
    counts: wgpu::Buffer,
    starts: wgpu::Buffer,
    /// `count`'s flag: whether a segment was deferred to the host.
    flags: wgpu::Buffer,
    /// The prefix sum's levels above `starts`.
    scan: ScanBuffers,
    /// The window's outputs: `u`, positions, first and second derivatives.
    outputs: [wgpu::Buffer; 4],
    /// Their `MAP_READ` copies; and one for the flags, the deferred counts and the starts.
    readback: [wgpu::Buffer; 4],
    starts_readback: wgpu::Buffer,
}

/// What placing on the device works with, borrowed from its `Gpu`.
pub(super) struct Placer<'a> {
    pub(super) device: &'a Device,
    pub(super) pipelines: &'a Pipelines,
    pub(super) scan: &'a Scan,
    /// A cap on the bytes of one output binding (`GpuOptions::with_max_chunk_bytes`).
    pub(super) max_chunk_bytes: Option<u64>,
}

/// What every chunk of one call shares: its buffers, tolerance, derivatives and window.
struct PlaceCall<'a> {
    b: &'a Buffers,
    tolerance: f64,
    derivatives: Derivatives,
    window: usize,
}

impl Placer<'_> {
    /// Samples `curves` within `tolerance` on the device and hands the result to `sink`. A
    /// segment whose walk is longer than one invocation may take (`LANE_WORK` in
    /// `shaders/place.wgsl`: thousands of samples in one segment) is placed and evaluated
    /// here, in f64, and its samples put in their place among the device's.
    pub(super) fn stream(
        &self,
        curves: &Curves,
        tolerance: f64,
        derivatives: Derivatives,
        sink: &mut (impl Sink + ?Sized),
    ) -> Result<Timings> {
        validate(tolerance)?;
        curves.check_f32()?;
        let dim = curves.dim();
        let budget = Budget::for_limits(&self.device.limits, self.max_chunk_bytes, dim, 1)?;
        // Chunks of segments as for one sample a segment: a node and segment table each,
        // and per segment a count and a start (4 bytes each, within the same bindings).
        let per_one = Layout::new(curves, &Sampling::PerSegment(1), Derivatives::None)?;
        let chunks = plan(curves, 1, &per_one.offsets, budget);
        let window = budget.samples;
        let mut timings = Timings {
            chunks: 0,
            ..Timings::default()
        };
        let mut out = Placed::default();
        out.segment_starts.push(0);
        if !chunks.is_empty() {
            self.device.scoped("placing samples on the device", || {
                let b = self.buffers(&chunks, dim, window, derivatives);
                let job = PlaceCall {
                    b: &b,
                    tolerance,
                    derivatives,
                    window,
                };
                for chunk in &chunks {
                    self.place_chunk(curves, chunk, &job, &mut out, &mut timings)?;
                }
                Ok(())
            })?;
        }
        let layout = out.layout(curves, tolerance, derivatives)?;
        sink.begin(&layout)?;
        if !layout.is_empty() {
            sink.chunk(&ChunkOut {
                samples: 0..layout.len(),
                points: &out.points,
                derivatives: derivatives.first().then_some(&out.derivatives[..]),
                second_derivatives: derivatives.second().then_some(&out.second_derivatives[..]),
            })?;
        }
        Ok(timings)
    }

    fn buffers(
        &self,
        chunks: &[Chunk],
        dim: usize,
        window: usize,
        derivatives: Derivatives,
    ) -> Buffers {
        use wgpu::BufferUsages as U;
        let d = &self.device.device;
        let nodes = chunks.iter().map(|c| c.nodes.len()).max().unwrap_or(0) as u64;
        let segments = chunks.iter().map(|c| c.segments).max().unwrap_or(0);
        let bytes = window as u64 * 4 * dim as u64;
        let output = |i: usize| {
            let size = match i {
                0 => window as u64 * 4,
                _ if i - 1 <= derivatives.order() as usize => bytes,
                _ => 16,
            };
            (
                buffer(d, "placed output", size, U::STORAGE | U::COPY_SRC),
                buffer(d, "placed readback", size, U::MAP_READ | U::COPY_DST),
            )
        };
        let [o0, o1, o2, o3] = [output(0), output(1), output(2), output(3)];
        let starts_bytes = (segments as u64 + 1) * 4;
        Buffers {
            params: buffer(d, "place params", 16, U::UNIFORM | U::COPY_DST),
            nodes: buffer(
                d,
                "nodes",
                nodes * 4 * node_floats(dim) as u64,
                U::STORAGE | U::COPY_DST,
            ),
            segments: buffer(
                d,
                "segments",
                segments as u64 * size_of::<SegmentEntry>() as u64,
                U::STORAGE | U::COPY_DST,
            ),
            counts: buffer(d, "counts", segments as u64 * 4, U::STORAGE | U::COPY_SRC),
            starts: buffer(
                d,
                "starts",
                starts_bytes,
                U::STORAGE | U::COPY_SRC | U::COPY_DST,
            ),
            flags: buffer(d, "flags", 4, U::STORAGE | U::COPY_SRC | U::COPY_DST),
            scan: ScanBuffers::new(d, segments + 1),
            outputs: [o0.0, o1.0, o2.0, o3.0],
            readback: [o0.1, o1.1, o2.1, o3.1],
            starts_readback: buffer(
                d,
                "starts readback",
                starts_bytes + 16,
                U::MAP_READ | U::COPY_DST,
            ),
        }
    }

    /// Counts, scans and places one chunk of segments, appending to `out`.
    fn place_chunk(
        &self,
        curves: &Curves,
        chunk: &Chunk,
        job: &PlaceCall<'_>,
        out: &mut Placed,
        timings: &mut Timings,
    ) -> Result<()> {
        let &PlaceCall {
            b,
            tolerance,
            derivatives,
            window,
        } = job;
        let (d, q, dim) = (&self.device.device, &self.device.queue, curves.dim());
        // Each of the chunk's segments: its spline, and its segment in it.
        let owners: Vec<(usize, usize)> = segments_from(curves, chunk.start)
            .take(chunk.segments)
            .collect();
        let t = Instant::now();
        let mut nodes = vec![0f32; chunk.nodes.len() * node_floats(dim)];
        let mut segments = vec![[0u32; 2]; chunk.segments];
        pack(curves, chunk, &mut nodes, &mut segments);
        timings.pack += t.elapsed();
        let t = Instant::now();
        q.write_buffer(&b.nodes, 0, bytemuck::cast_slice(&nodes));
        q.write_buffer(&b.segments, 0, bytemuck::cast_slice(&segments));
        let params = |first: usize, count: usize| PlaceParams {
            segments: chunk.segments as u32,
            first: first as u32,
            count: count as u32,
            tolerance: checked_against(tolerance) as f32,
        };
        q.write_buffer(&b.params, 0, bytemuck::bytes_of(&params(0, 0)));
        timings.upload += t.elapsed();

        // Count, scan, and bring the starts back.
        let count = self.placing("count", dim, Derivatives::None)?;
        let group = self.group(
            &count,
            &[
                (0, &b.params),
                (1, &b.nodes),
                (2, &b.segments),
                (3, &b.counts),
                (4, &b.starts),
                (5, &b.flags),
            ],
        );
        let mut encoder = d.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("count"),
        });
        encoder.clear_buffer(&b.flags, 0, None);
        dispatch(
            &mut encoder,
            &count,
            &group,
            ((chunk.segments as u32).div_ceil(TILE), 1),
        );
        encoder.copy_buffer_to_buffer(&b.flags, 0, &b.starts_readback, 0, 4);
        let t = Instant::now();
        self.device.wait(q.submit([encoder.finish()]))?;
        timings.wait += t.elapsed();
        let deferred = self.read(&b.starts_readback, 4, |bytes| {
            bytemuck::cast_slice::<u8, u32>(bytes)[0]
        })?;
        // Segments whose walk is too long for one invocation: placed here, in f64, their
        // counts written where the scan will read them.
        let host = if deferred == 0 {
            Vec::new()
        } else {
            self.place_on_host(curves, &owners, b, tolerance)?
        };

        // The prefix sum, and the starts back.
        let mut encoder = d.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("scan"),
        });
        self.scan
            .record(d, q, &mut encoder, &b.starts, &b.scan, chunk.segments + 1);
        let starts_bytes = (chunk.segments as u64 + 1) * 4;
        encoder.copy_buffer_to_buffer(&b.starts, 0, &b.starts_readback, 0, starts_bytes);
        let t = Instant::now();
        self.device.wait(q.submit([encoder.finish()]))?;
        timings.wait += t.elapsed();
        let t = Instant::now();
        let starts = self.read(&b.starts_readback, starts_bytes, |bytes| {
            bytemuck::cast_slice::<u8, u32>(bytes)[..=chunk.segments].to_vec()
        })?;
        timings.readback += t.elapsed();
        if starts.windows(2).any(|w| w[1] <= w[0]) {
            return Err(Error::TooLarge {
                what: format!("samples within tolerance {}", shortest(tolerance)),
                bytes: u128::MAX,
            });
        }
        let total = starts[chunk.segments] as usize;
        let base = out.points.len() / dim;
        out.reserve(total, dim, derivatives)?;
        out.segment_starts
            .extend(starts[1..].iter().map(|&s| base + s as usize));

        // Place the samples, a window at a time.
        let place = self.placing("place", dim, derivatives)?;
        let group = self.group(
            &place,
            &[
                (0, &b.params),
                (1, &b.nodes),
                (2, &b.segments),
                (3, &b.counts),
                (4, &b.starts),
                (6, &b.outputs[0]),
                (7, &b.outputs[1]),
                (8, &b.outputs[2]),
                (9, &b.outputs[3]),
            ],
        );
        let arrays = 1 + derivatives.arrays();
        for first in (0..total).step_by(window) {
            let samples = window.min(total - first);
            q.write_buffer(&b.params, 0, bytemuck::bytes_of(&params(first, samples)));
            let mut encoder = d.create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("place"),
            });
            dispatch(
                &mut encoder,
                &place,
                &group,
                ((chunk.segments as u32).div_ceil(TILE), 1),
            );
            for i in 0..arrays {
                let bytes = (samples * if i == 0 { 1 } else { dim } * 4) as u64;
                encoder.copy_buffer_to_buffer(&b.outputs[i], 0, &b.readback[i], 0, bytes);
            }
            let t = Instant::now();
            self.device.wait(q.submit([encoder.finish()]))?;
            timings.wait += t.elapsed();
            let t = Instant::now();
            self.read(&b.readback[0], (samples * 4) as u64, |bytes| {
                parameters(
                    curves,
                    &owners,
                    &starts,
                    first,
                    &bytemuck::cast_slice(bytes)[..samples],
                    &mut out.t,
                );
            })?;
            let floats = samples * dim;
            for (i, target) in [
                &mut out.points,
                &mut out.derivatives,
                &mut out.second_derivatives,
            ]
            .into_iter()
            .enumerate()
            .take(arrays - 1)
            {
                self.read(&b.readback[i + 1], (floats * 4) as u64, |bytes| {
                    // In parallel: the copy, and the first touch of the fresh memory.
                    let floats = &bytemuck::cast_slice::<u8, f32>(bytes)[..floats];
                    target.par_extend(floats.par_iter().copied());
                })?;
            }
            for &Deferred { g, s, k, ref us } in &host {
                let own = starts[g] as usize..starts[g + 1] as usize;
                let (lo, hi) = (own.start.max(first), own.end.min(first + samples));
                if lo < hi {
                    let at = base + lo;
                    crate::with_dim!(dim, D => fill::<D>(curves, s, k, &us[lo - own.start..hi - own.start], at, derivatives, out));
                }
            }
            timings.readback += t.elapsed();
            timings.chunks += 1;
            timings.chunk_bytes = timings.chunk_bytes.max(floats as u64 * 4);
        }
        Ok(())
    }

    /// Places the chunk's deferred segments (marked `HOST` in `counts`; `owners` each of
    /// the chunk's segments' spline and segment in it) here: their `u` in f64 (with the
    /// final knot's 1 for a spline's last segment), and their counts written into `starts`
    /// for the scan to read.
    fn place_on_host(
        &self,
        curves: &Curves,
        owners: &[(usize, usize)],
        b: &Buffers,
        tolerance: f64,
    ) -> Result<Vec<Deferred>> {
        const HOST: u32 = 0x4000_0000;
        let bytes = owners.len() as u64 * 4;
        let mut encoder =
            self.device
                .device
                .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                    label: Some("deferred counts"),
                });
        encoder.copy_buffer_to_buffer(&b.counts, 0, &b.starts_readback, 0, bytes);
        self.device
            .wait(self.device.queue.submit([encoder.finish()]))?;
        let counts = self.read(&b.starts_readback, bytes, |bytes| {
            bytemuck::cast_slice::<u8, u32>(bytes).to_vec()
        })?;
        let mut host = Vec::new();
        let deferred = counts
            .iter()
            .zip(owners)
            .enumerate()
            .filter(|(_, (c, _))| **c == HOST);
        for (g, (_, &(s, k))) in deferred {
            let mut us = Vec::new();
            crate::with_dim!(curves.dim(), D => Local::<D>::of(curves, s, k).place(tolerance, &mut us))
                .map_err(|_| too_many(s, k, tolerance))?;
            if k + 1 == curves.segments(s) {
                us.push(1.0);
            }
            let count = us.len() as u32;
            self.device
                .queue
                .write_buffer(&b.starts, g as u64 * 4, bytemuck::bytes_of(&count));
            host.push(Deferred { g, s, k, us });
        }
        Ok(host)
    }

    fn placing(
        &self,
        entry: &'static str,
        dim: usize,
        derivatives: Derivatives,
    ) -> Result<wgpu::ComputePipeline> {
        self.pipelines.placing(self.device, entry, dim, derivatives)
    }

    fn group(
        &self,
        pipeline: &wgpu::ComputePipeline,
        entries: &[(u32, &wgpu::Buffer)],
    ) -> wgpu::BindGroup {
        let entries: Vec<wgpu::BindGroupEntry> = entries
            .iter()
            .map(|&(binding, buffer)| wgpu::BindGroupEntry {
                binding,
                resource: buffer.as_entire_binding(),
            })
            .collect();
        self.device
            .device
            .create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("place"),
                layout: &pipeline.get_bind_group_layout(0),
                entries: &entries,
            })
    }

    /// Maps `bytes` of `buffer`, hands them to `f`, and unmaps.
    fn read<T>(&self, buffer: &wgpu::Buffer, bytes: u64, f: impl FnOnce(&[u8]) -> T) -> Result<T> {
        self.device.read(buffer, bytes, "placed samples", f)
    }
}

/// Writes samples `at..` of `out` from segment `k` of spline `s` at the local parameters
/// `us` placed on the host: `t`, and positions and derivatives in f64, rounded.
fn fill<const D: usize>(
    curves: &Curves,
    s: usize,
    k: usize,
    us: &[f64],
    at: usize,
    derivatives: Derivatives,
    out: &mut Placed,
) {
    let l = Local::<D>::of(curves, s, k);
    let x = curves.knots(s);
    let (a, b) = (x[k], x[k + 1]);
    let h = b - a;
    let scale = |v: [f64; D], by: f64| v.map(|x| (x * by) as f32);
    for (j, &u) in (at..).zip(us) {
        out.t[j] = if u >= 1.0 { b } else { a + u * h };
        let range = j * D..(j + 1) * D;
        out.points[range.clone()].copy_from_slice(&scale(l.at(u), 1.0));
        if derivatives.first() {
            out.derivatives[range.clone()].copy_from_slice(&scale(l.d1(u), 1.0 / h));
        }
        if derivatives.second() {
            out.second_derivatives[range].copy_from_slice(&scale(l.d2(u), 1.0 / (h * h)));
        }
    }
}

/// The spline and segment of each of a chunk's segments in turn, from segment `start.1`
/// of spline `start.0`.
fn segments_from(curves: &Curves, start: (usize, usize)) -> impl Iterator<Item = (usize, usize)> {
    std::iter::successors(Some(start), |&at| Some(next_segment(curves, at)))
}

/// The segment after segment `k` of spline `s`: the next in the spline, or the next
/// spline's first.
fn next_segment(curves: &Curves, (s, k): (usize, usize)) -> (usize, usize) {
    if k + 1 == curves.segments(s) {
        (s + 1, 0)
    } else {
        (s, k + 1)
    }
}

/// A segment placed on the host: the chunk's segment `g`, segment `k` of spline `s`, and
/// the local parameters of its samples.
struct Deferred {
    g: usize,
    s: usize,
    k: usize,
    us: Vec<f64>,
}

/// Appends `t = x_k + u h` for the samples of a chunk from its sample `first` on, one per
/// `u` (`starts` the chunk's scanned counts, `owners` each of its segments' spline and
/// segment in it): exactly `x_k` at `u = 0` and the final knot at `u = 1`. In parallel:
/// each thread's run of samples finds its first segment by a binary search over the
/// starts and walks on from there.
fn parameters(
    curves: &Curves,
    owners: &[(usize, usize)],
    starts: &[u32],
    first: usize,
    us: &[f32],
    t: &mut Vec<f64>,
) {
    t.par_extend(us.par_iter().enumerate().with_min_len(1 << 14).map_init(
        || None,
        |segment: &mut Option<usize>, (j, &u)| {
            let i = first + j;
            let g = match *segment {
                Some(g) if i >= starts[g] as usize => g,
                _ => starts.partition_point(|&s| s as usize <= i) - 1,
            };
            let g = (g..)
                .find(|&g| i < starts[g + 1] as usize)
                .expect("in the chunk");
            *segment = Some(g);
            let (s, k) = owners[g];
            let x = curves.knots(s);
            let (a, b) = (x[k], x[k + 1]);
            if u >= 1.0 {
                b
            } else {
                a + f64::from(u) * (b - a)
            }
        },
    ));
}

/// Everything placed so far: the knot parameter and values of every sample, and the first
/// sample of every segment (then the total).
#[derive(Default)]
struct Placed {
    t: Vec<f64>,
    points: Vec<f32>,
    derivatives: Vec<f32>,
    second_derivatives: Vec<f32>,
    segment_starts: Vec<usize>,
}

impl Placed {
    /// Room for `samples` more, refused (not aborted) when memory cannot hold them.
    fn reserve(&mut self, samples: usize, dim: usize, derivatives: Derivatives) -> Result<()> {
        let too_large = |_| Error::TooLarge {
            what: "samples placed within the tolerance".into(),
            bytes: samples as u128 * (8 + 4 * dim as u128 * (1 + derivatives.arrays() as u128)),
        };
        self.t.try_reserve(samples).map_err(too_large)?;
        self.points.try_reserve(samples * dim).map_err(too_large)?;
        if derivatives.first() {
            self.derivatives
                .try_reserve(samples * dim)
                .map_err(too_large)?;
        }
        if derivatives.second() {
            self.second_derivatives
                .try_reserve(samples * dim)
                .map_err(too_large)?;
        }
        Ok(())
    }

    fn layout(
        &mut self,
        curves: &Curves,
        tolerance: f64,
        derivatives: Derivatives,
    ) -> Result<Layout> {
        // Spline s's first sample is that of its first segment.
        let mut offsets = Vec::with_capacity(curves.len() + 1);
        let mut g = 0;
        for s in 0..curves.len() {
            offsets.push(self.segment_starts[g]);
            g += curves.segments(s);
        }
        offsets.push(self.segment_starts[g]);
        let t = std::mem::take(&mut self.t);
        let placement = Placement {
            parameters: Parameters::new(t, offsets.clone())?,
            segments: std::mem::take(&mut self.segment_starts),
        };
        Ok(Layout {
            sampling: Sampling::Tolerance(tolerance),
            derivatives,
            dim: curves.dim(),
            offsets,
            placement: Some(Arc::new(placement)),
        })
    }
}
