//! The stream of chunks in flight: each chunk packed, uploaded and dispatched while the
//! previous one runs, then read back into the caller's [`Sink`] in order (two slots, two
//! chunks in flight); and the kernel alone, timed for benchmarks.

use std::ops::Range;
use std::sync::{Arc, mpsc};
use std::time::Duration;
use web_time::Instant;

use super::buffers::{
    Slot, SlotPool, SlotSizes, Transfer, pack_eval, pack_queries, prepare, upload,
};
use super::device::Device;
use super::layout::{AtChunk, AtParams, Chunk, EvalParams, TILE};
use super::pipelines::{Kernel, Pipelines, Shape, dispatch_timed};
use super::plan::{Budget, plan, plan_at};
use crate::curves::Curves;
use crate::error::{Error, Result};
use crate::samples::{ChunkOut, Samples, Sink};
use crate::sampling::Placement;
use crate::sampling::{Derivatives, Extrapolate, Layout, Parameters, Sampling};

/// How a [`super::Gpu`] evaluates: its kernel shape, memory path and chunk cap.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Settings {
    pub(crate) shape: Shape,
    pub(crate) transfer: Transfer,
    pub(crate) max_chunk_bytes: Option<u64>,
}

/// Everything a stream works with, borrowed from its `Gpu`.
#[derive(Clone, Copy)]
pub(crate) struct Context<'a> {
    pub(crate) device: &'a Device,
    pub(crate) pipelines: &'a Pipelines,
    pub(crate) pool: &'a SlotPool,
    pub(crate) settings: Settings,
}

/// Where the time of a GPU evaluation went (CPU-side wall time of each phase; with two
/// chunks in flight the device works while the CPU packs and copies).
#[derive(Debug, Clone, Copy, Default)]
pub struct Timings {
    /// Packing control data into f32 tables.
    pub pack: Duration,
    /// Handing the tables to the device.
    pub upload: Duration,
    /// Waiting for the device to finish.
    pub wait: Duration,
    /// Reading results into the caller's sink.
    pub readback: Duration,
    /// Chunks dispatched.
    pub chunks: usize,
    /// Output bytes (positions) of the largest chunk.
    pub chunk_bytes: u64,
}

/// What every chunk of one streamed call shares: its pipeline, derivatives and dim.
struct Call<'a> {
    pipeline: &'a wgpu::ComputePipeline,
    derivatives: Derivatives,
    dim: usize,
}

/// A chunk submitted and not yet read back.
struct InFlight {
    samples: Range<usize>,
    submission: wgpu::SubmissionIndex,
    mapped: mpsc::Receiver<Result<(), wgpu::BufferAsyncError>>,
    bytes: u64,
}

/// The most samples per segment `eval_lanes` takes (one invocation loops over them).
const LANES_MAX_SAMPLES: u32 = 16_384;

/// The most samples per segment on a CPU adapter: `eval` loops over up to S of them in one
/// invocation, and llvmpipe ends an invocation's loops after 65 535 iterations in all.
pub const CPU_ADAPTER_MAX_SAMPLES: u32 = 65_000;

/// What one call evaluates: the layout and the chunks, by kernel.
struct Job {
    layout: Layout,
    work: Chunks,
}

/// A call's chunks, as the kernel that evaluates them takes them.
enum Chunks {
    /// S samples per segment: the basis table and the segment chunks.
    Segments {
        per: u32,
        table: Vec<[f32; 12]>,
        chunks: Vec<Chunk>,
    },
    /// Given parameters, or parameters placed within a tolerance (on the CPU).
    At {
        parameters: AtParameters,
        extrapolate: Extrapolate,
        chunks: Vec<AtChunk>,
    },
}

/// The parameters of [`Chunks::At`], shared with its layout: the caller's, or placed.
enum AtParameters {
    Parameters(Arc<Parameters>),
    Placed(Arc<Placement>),
}

impl AtParameters {
    fn get(&self) -> &Parameters {
        match self {
            AtParameters::Parameters(p) => p,
            AtParameters::Placed(p) => &p.parameters,
        }
    }
}

impl Chunks {
    fn chunks(&self) -> usize {
        match self {
            Chunks::Segments { chunks, .. } => chunks.len(),
            Chunks::At { chunks, .. } => chunks.len(),
        }
    }

    /// Chunk `i`'s samples and its counts for the kernel's parameters: segments, or
    /// queries and runs.
    fn chunk(&self, i: usize) -> (Range<usize>, [usize; 2]) {
        match self {
            Chunks::Segments { chunks, .. } => (chunks[i].samples.clone(), [chunks[i].segments, 0]),
            Chunks::At { chunks, .. } => {
                let c = &chunks[i];
                (c.samples.clone(), [c.samples.len(), c.runs])
            }
        }
    }

    /// The kernel's parameters for a chunk of `counts` (from [`Chunks::chunk`]).
    fn params(&self, counts: [usize; 2]) -> [u8; 16] {
        let [n, runs] = counts.map(|c| c as u32);
        match self {
            Chunks::Segments { .. } => bytemuck::cast(EvalParams {
                segments: n,
                pad: [0; 3],
            }),
            Chunks::At { .. } => bytemuck::cast(AtParams {
                queries: n,
                runs,
                pad: [0; 2],
            }),
        }
    }

    /// The invocations a chunk's dispatch needs in `shape`: one per segment; for `at`, one
    /// per query (tiles) or per run of a spline's queries (lanes).
    fn invocations(&self, counts: [usize; 2], shape: Shape) -> usize {
        match (self, shape) {
            (Chunks::At { .. }, Shape::Lanes) => counts[1],
            _ => counts[0],
        }
    }

    /// The shape this work runs in: `shape`, except that more than [`LANES_MAX_SAMPLES`]
    /// samples per segment take the tiles (`eval_lanes` would loop over them all in one
    /// invocation, and llvmpipe ends an invocation's loops after 65 535 iterations).
    fn shape(&self, shape: Shape) -> Shape {
        match self {
            Chunks::Segments { per, .. } if *per > LANES_MAX_SAMPLES => Shape::Tiles,
            _ => shape,
        }
    }

    /// The pipeline's kernel and S for `kernel` (eval or its ceiling) on this work.
    fn kernel(&self, kernel: Kernel) -> (Kernel, u32) {
        match self {
            Chunks::Segments { per, .. } => (kernel, *per),
            Chunks::At { .. } => (Kernel::At, 1),
        }
    }

    fn sizes(&self, dim: usize, derivatives: Derivatives) -> SlotSizes {
        match self {
            Chunks::Segments { chunks, per, .. } => {
                SlotSizes::for_chunks(chunks, dim, *per, derivatives)
            }
            Chunks::At { chunks, .. } => SlotSizes::for_at(chunks, dim, derivatives),
        }
    }

    /// Packs chunk `i` into the slot's host tables.
    fn pack(&self, slot: &mut Slot, curves: &Curves, i: usize) {
        match self {
            Chunks::Segments { table, chunks, .. } => pack_eval(slot, curves, &chunks[i], table),
            Chunks::At {
                parameters,
                extrapolate,
                chunks,
            } => pack_queries(slot, curves, parameters.get(), *extrapolate, &chunks[i]),
        }
    }
}

impl Context<'_> {
    /// The layout of `curves` under `sampling` and the chunks it is cut into on this device.
    fn job(&self, curves: &Curves, sampling: &Sampling, derivatives: Derivatives) -> Result<Job> {
        curves.check_f32()?;
        let layout = Layout::new(curves, sampling, derivatives)?;
        let (limits, cap, dim) = (
            &self.device.limits,
            self.settings.max_chunk_bytes,
            curves.dim(),
        );
        let work = match sampling {
            Sampling::PerSegment(per) => {
                if *per > CPU_ADAPTER_MAX_SAMPLES
                    && self.device.info.device_type == wgpu::DeviceType::Cpu
                {
                    return Err(Error::Invalid(format!(
                        "{per} samples per segment: a CPU adapter ({}) takes at most \
                         {CPU_ADAPTER_MAX_SAMPLES} (llvmpipe ends an invocation's loops after \
                         65 535 iterations); use --backend cpu",
                        self.device.info.name
                    )));
                }
                let budget = Budget::for_limits(limits, cap, dim, *per)?;
                Chunks::Segments {
                    per: *per,
                    table: crate::basis::table(*per),
                    chunks: plan(curves, *per as usize, &layout.offsets, budget),
                }
            }
            Sampling::At {
                parameters,
                extrapolate,
            } => {
                let budget = Budget::for_limits(limits, cap, dim, 1)?;
                Chunks::At {
                    parameters: AtParameters::Parameters(Arc::clone(parameters)),
                    extrapolate: *extrapolate,
                    chunks: plan_at(curves, &layout.offsets, budget)?,
                }
            }
            // Placed on the CPU (in `Layout::new`), evaluated here at those parameters: for
            // `resident` (`stream` places on the device).
            Sampling::Tolerance(_) => {
                let budget = Budget::for_limits(limits, cap, dim, 1)?;
                let placement = layout.placement.as_ref().expect("placed with the layout");
                Chunks::At {
                    parameters: AtParameters::Placed(Arc::clone(placement)),
                    extrapolate: Extrapolate::Extend,
                    chunks: plan_at(curves, &layout.offsets, budget)?,
                }
            }
        };
        Ok(Job { layout, work })
    }

    fn pipeline(
        &self,
        work: &Chunks,
        kernel: Kernel,
        dim: usize,
        derivatives: Derivatives,
    ) -> Result<wgpu::ComputePipeline> {
        let (kernel, per) = work.kernel(kernel);
        let shape = work.shape(self.settings.shape);
        self.pipelines
            .get(self.device, shape, kernel, dim, per, derivatives)
    }

    fn prepare(&self, slot: &mut Slot, sizes: SlotSizes) -> wgpu::BindGroup {
        let (layout, transfer) = (&self.pipelines.layout, self.settings.transfer);
        prepare(self.device, layout, transfer, slot, sizes)
    }

    /// Samples `curves`, telling `sink` the layout and then handing it each chunk's
    /// results in order; memory stays bounded by the chunk size whatever the total.
    pub(crate) fn stream(
        &self,
        curves: &Curves,
        sampling: &Sampling,
        derivatives: Derivatives,
        sink: &mut (impl Sink + ?Sized),
    ) -> Result<Timings> {
        let job = self.job(curves, sampling, derivatives)?;
        let (dim, work) = (curves.dim(), &job.work);
        sink.begin(&job.layout)?;
        let sizes = work.sizes(dim, derivatives);
        let count = work.chunks();
        let mut timings = Timings {
            chunks: count,
            chunk_bytes: (0..count)
                .map(|i| (work.chunk(i).0.len() * dim * 4) as u64)
                .max()
                .unwrap_or(0),
            ..Timings::default()
        };
        if count == 0 {
            return Ok(timings);
        }
        let pipeline = self.pipeline(work, Kernel::Eval, dim, derivatives)?;
        let call = Call {
            pipeline: &pipeline,
            derivatives,
            dim,
        };
        let mut slots = self.pool.take(self.device);
        let result = self.device.scoped("evaluating", || {
            let groups: Vec<wgpu::BindGroup> = slots
                .iter_mut()
                .map(|slot| self.prepare(slot, sizes))
                .collect();
            let mut in_flight: [Option<InFlight>; 2] = [None, None];
            for i in 0..count {
                let at = i % 2;
                if let Some(f) = in_flight[at].take() {
                    self.finish(&slots[at], f, derivatives, dim, &mut timings, sink)?;
                }
                let (samples, invocations) =
                    self.load(work, &mut slots[at], curves, i, &mut timings)?;
                let f = self.submit(&call, &slots[at], &groups[at], samples, invocations);
                in_flight[at] = Some(f);
            }
            // Chunk i went to slot i % 2: the older of the last two is in slot count % 2.
            for at in [count % 2, (count + 1) % 2] {
                if let Some(f) = in_flight[at].take() {
                    self.finish(&slots[at], f, derivatives, dim, &mut timings, sink)?;
                }
            }
            Ok(())
        });
        self.pool.give_back(slots, result.is_ok());
        result.map(|()| timings)
    }

    /// Packs chunk `i` into `slot` and hands its tables to the device, noting the time each
    /// took; returns the chunk's samples and the invocations its dispatch needs.
    fn load(
        &self,
        work: &Chunks,
        slot: &mut Slot,
        curves: &Curves,
        i: usize,
        timings: &mut Timings,
    ) -> Result<(Range<usize>, usize)> {
        let t = Instant::now();
        work.pack(slot, curves, i);
        timings.pack += t.elapsed();
        let (samples, counts) = work.chunk(i);
        let t = Instant::now();
        upload(
            self.device,
            self.settings.transfer,
            slot,
            &work.params(counts),
        )?;
        timings.upload += t.elapsed();
        Ok((
            samples,
            work.invocations(counts, work.shape(self.settings.shape)),
        ))
    }

    /// Evaluates into buffers that stay on the device (see [`Resident`]): chunk by chunk,
    /// each chunk's results copied on the device to its place in them.
    pub(crate) fn resident(
        &self,
        curves: &Curves,
        sampling: &Sampling,
        derivatives: Derivatives,
    ) -> Result<Resident> {
        let job = self.job(curves, sampling, derivatives)?;
        let bytes = (job.layout.floats() * 4) as u64;
        let limit = self.device.limits.max_buffer_size;
        if bytes > limit {
            return Err(Error::TooLarge {
                what: format!(
                    "device-resident samples (the device's buffers hold at most {limit} bytes)"
                ),
                bytes: u128::from(bytes),
            });
        }
        let d = &self.device.device;
        let buffer = |label| {
            d.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: bytes.max(16).next_multiple_of(16),
                usage: wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::VERTEX
                    | wgpu::BufferUsages::COPY_DST
                    | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            })
        };
        let out = self
            .device
            .scoped("allocating device-resident samples", || {
                Ok(Resident {
                    points: buffer("resident points"),
                    derivatives: derivatives.first().then(|| buffer("resident derivatives")),
                    second_derivatives: derivatives
                        .second()
                        .then(|| buffer("resident second derivatives")),
                    layout: job.layout.clone(),
                })
            })?;
        self.fill(curves, &job, &out)?;
        Ok(out)
    }

    /// Evaluates `curves` again into `out`'s buffers, which must have their layout (the
    /// same sampling, and the same samples per spline).
    pub(crate) fn resident_into(&self, curves: &Curves, out: &Resident) -> Result<()> {
        let layout = &out.layout;
        let job = self.job(curves, &layout.sampling, layout.derivatives)?;
        if job.layout != *layout {
            return Err(Error::Invalid(format!(
                "the device-resident samples are laid out for {} splines ({} samples, {}); \
                 these curves give {} splines ({} samples)",
                layout.splines(),
                layout.len(),
                layout.sampling,
                job.layout.splines(),
                job.layout.len()
            )));
        }
        self.fill(curves, &job, out)
    }

    /// Evaluates `job` into `out`'s buffers, laid out for it.
    fn fill(&self, curves: &Curves, job: &Job, out: &Resident) -> Result<()> {
        let (dim, work, derivatives) = (curves.dim(), &job.work, job.layout.derivatives);
        let d = &self.device.device;
        let count = work.chunks();
        if count == 0 {
            return Ok(());
        }
        let mut slots = self.pool.take(self.device);
        let result = self.device.scoped("evaluating on the device", || {
            let pipeline = self.pipeline(work, Kernel::Eval, dim, derivatives)?;
            let slot = &mut slots[0];
            let group = self.prepare(slot, work.sizes(dim, derivatives));
            let targets = [
                Some(&out.points),
                out.derivatives.as_ref(),
                out.second_derivatives.as_ref(),
            ];
            for i in 0..count {
                let (samples, invocations) =
                    self.load(work, slot, curves, i, &mut Timings::default())?;
                let mut encoder = d.create_command_encoder(&wgpu::CommandEncoderDescriptor {
                    label: Some("eval, resident"),
                });
                dispatch(&mut encoder, &pipeline, &group, invocations, None);
                let (at, size) = (
                    (samples.start * dim * 4) as u64,
                    (samples.len() * dim * 4) as u64,
                );
                for (output, target) in slot
                    .outputs
                    .iter()
                    .zip(targets)
                    .filter_map(|(o, t)| Some((o, t?)))
                {
                    encoder.copy_buffer_to_buffer(output.get(), 0, target, at, size);
                }
                // The slot's tables are rewritten for the next chunk: wait for this one.
                self.device
                    .wait(self.device.queue.submit([encoder.finish()]))?;
            }
            Ok(())
        });
        self.pool.give_back(slots, result.is_ok());
        result
    }

    /// Dispatches one uploaded chunk (and its copies to staging), then asks for its
    /// results to be mapped.
    fn submit(
        &self,
        call: &Call<'_>,
        slot: &Slot,
        group: &wgpu::BindGroup,
        samples: Range<usize>,
        invocations: usize,
    ) -> InFlight {
        let &Call {
            pipeline,
            derivatives,
            dim,
        } = call;
        let bytes = (samples.len() * dim * 4) as u64;
        let mut encoder =
            self.device
                .device
                .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                    label: Some("eval"),
                });
        dispatch(&mut encoder, pipeline, group, invocations, None);
        let arrays = derivatives.arrays();
        if let Some(copies) = &slot.staging {
            for (output, copy) in slot.outputs.iter().zip(copies).take(arrays) {
                encoder.copy_buffer_to_buffer(output.get(), 0, copy.get(), 0, bytes);
            }
        }
        let submission = self.device.queue.submit([encoder.finish()]);
        let (tx, rx) = mpsc::channel();
        for buffer in (0..arrays).map(|i| slot.readback(i)) {
            let tx = tx.clone();
            buffer.map_async(wgpu::MapMode::Read, ..bytes, move |r| {
                let _ = tx.send(r);
            });
        }
        InFlight {
            samples,
            submission,
            mapped: rx,
            bytes,
        }
    }

    /// Waits for a chunk, hands its mapped results to `sink`, and unmaps.
    fn finish(
        &self,
        slot: &Slot,
        f: InFlight,
        derivatives: Derivatives,
        dim: usize,
        timings: &mut Timings,
        sink: &mut (impl Sink + ?Sized),
    ) -> Result<()> {
        let bound = self.device.wait_bound;
        let t = Instant::now();
        self.device.wait(f.submission)?;
        timings.wait += t.elapsed();
        let arrays = derivatives.arrays();
        for _ in 0..arrays {
            // Another thread's poll may be the one that runs this map's callback: wait for
            // it, within the bound, rather than assume it has already run.
            match f.mapped.recv_timeout(bound) {
                Ok(Ok(())) => {}
                Ok(Err(e)) => return Err(Error::gpu_from("reading results back", e)),
                Err(_) => {
                    return Err(Error::gpu(
                        "reading results back: the mapping never completed",
                    ));
                }
            }
        }
        let t = Instant::now();
        let floats = f.samples.len() * dim;
        {
            let views = (0..arrays)
                .map(|i| {
                    slot.readback(i)
                        .get_mapped_range(..f.bytes)
                        .map_err(|e| Error::gpu_from("reading results back", e))
                })
                .collect::<Result<Vec<_>>>()?;
            let array = |i: usize| -> Option<&[f32]> {
                views.get(i).map(|v| &bytemuck::cast_slice(v)[..floats])
            };
            sink.chunk(&ChunkOut {
                samples: f.samples.clone(),
                points: array(0).expect("positions are always read back"),
                derivatives: array(1),
                second_derivatives: array(2),
            })?;
        }
        for i in 0..arrays {
            slot.readback(i).unmap();
        }
        timings.readback += t.elapsed();
        Ok(())
    }

    /// The time of `kernel`'s dispatches alone, summed over the chunks: on the host's clock
    /// from submit to done, and, where the device writes timestamps, on the device's.
    pub(crate) fn time_kernel(
        &self,
        curves: &Curves,
        sampling: &Sampling,
        kernel: Kernel,
    ) -> Result<KernelTime> {
        let job = self.job(curves, sampling, Derivatives::None)?;
        let (dim, work) = (curves.dim(), &job.work);
        let pipeline = self.pipeline(work, kernel, dim, Derivatives::None)?;
        let mut slots = self.pool.take(self.device);
        let result = self.device.scoped("timing the kernel", || {
            let slot = &mut slots[0];
            let group = self.prepare(slot, work.sizes(dim, Derivatives::None));
            let clock = self.device.timestamps.then(|| Stopwatch::new(self.device));
            let mut total = KernelTime {
                wall: Duration::ZERO,
                device: clock.as_ref().map(|_| Duration::ZERO),
            };
            for i in 0..work.chunks() {
                let (_, invocations) = self.load(work, slot, curves, i, &mut Timings::default())?;
                self.device.wait(self.device.queue.submit([]))?;
                let mut encoder =
                    self.device
                        .device
                        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                            label: Some("timed"),
                        });
                let writes = clock.as_ref().map(Stopwatch::writes);
                dispatch(&mut encoder, &pipeline, &group, invocations, writes);
                if let Some(c) = &clock {
                    c.resolve(&mut encoder);
                }
                let command = encoder.finish();
                let t = Instant::now();
                let submission = self.device.queue.submit([command]);
                self.device.wait(submission)?;
                total.wall += t.elapsed();
                if let (Some(c), Some(d)) = (&clock, &mut total.device) {
                    *d += c.read(self.device)?;
                }
            }
            Ok(total)
        });
        self.pool.give_back(slots, result.is_ok());
        result
    }
}

/// Samples kept on the device: f32 arrays laid out as [`crate::Samples`]' (sample `i` at
/// `i * dim` floats), in buffers usable as storage and as vertex input (`STORAGE | VERTEX |
/// COPY_SRC | COPY_DST`), made on the [`crate::gpu::Gpu`]'s device. Nothing is read back.
#[derive(Debug)]
pub struct Resident {
    /// Where each spline's samples are, and how they were taken.
    pub layout: Layout,
    /// Positions, `dim` f32 per sample.
    pub points: wgpu::Buffer,
    /// First derivatives, when asked for.
    pub derivatives: Option<wgpu::Buffer>,
    /// Second derivatives, when asked for.
    pub second_derivatives: Option<wgpu::Buffer>,
}

impl Resident {
    /// Reads the samples back from the device into memory, each array through a
    /// `MAP_READ` copy, the mappings awaited: the async face's readback.
    pub async fn read(&self, gpu: &super::Gpu) -> Result<Samples> {
        let device = &gpu.device;
        let bytes = (self.layout.floats() * 4) as u64;
        let arrays = [
            Some(&self.points),
            self.derivatives.as_ref(),
            self.second_derivatives.as_ref(),
        ];
        let copies = device.scoped("reading device-resident samples", || {
            let mut encoder =
                device
                    .device
                    .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                        label: Some("resident readback"),
                    });
            let copies: Vec<Option<wgpu::Buffer>> = arrays
                .iter()
                .map(|a| {
                    a.map(|from| {
                        let to = super::buffers::buffer(
                            &device.device,
                            "resident readback",
                            bytes,
                            wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                        );
                        encoder.copy_buffer_to_buffer(from, 0, &to, 0, bytes);
                        to
                    })
                })
                .collect();
            device.queue.submit([encoder.finish()]);
            Ok(copies)
        })?;
        let mut out = Vec::with_capacity(3);
        for copy in copies {
            out.push(match copy {
                Some(b) if bytes > 0 => Some(
                    device
                        .read_async(&b, bytes, "device-resident samples", |v| {
                            bytemuck::cast_slice::<u8, f32>(v).to_vec()
                        })
                        .await?,
                ),
                Some(_) => Some(Vec::new()),
                None => None,
            });
        }
        let mut out = out.into_iter();
        Ok(Samples {
            layout: self.layout.clone(),
            points: out.next().flatten().unwrap_or_default(),
            derivatives: out.next().flatten(),
            second_derivatives: out.next().flatten(),
        })
    }
}

/// How long a kernel took: on the host's clock, and on the device's where it keeps one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KernelTime {
    /// From submit to the end of the wait, on the host.
    pub wall: Duration,
    /// From the start to the end of the compute passes, by the device's timestamps
    /// (`None` where the device offers no `TIMESTAMP_QUERY`).
    pub device: Option<Duration>,
}

/// Two device timestamps around a compute pass, resolved into a buffer the host reads.
struct Stopwatch {
    queries: wgpu::QuerySet,
    resolved: wgpu::Buffer,
    read: wgpu::Buffer,
    /// Nanoseconds per tick.
    period: f64,
}

impl Stopwatch {
    fn new(device: &Device) -> Self {
        let d = &device.device;
        let buffer = |label, usage| {
            d.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: 16,
                usage,
                mapped_at_creation: false,
            })
        };
        Stopwatch {
            queries: d.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("kernel timestamps"),
                ty: wgpu::QueryType::Timestamp,
                count: 2,
            }),
            resolved: buffer(
                "resolved timestamps",
                wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
            ),
            read: buffer(
                "read timestamps",
                wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            ),
            period: f64::from(device.queue.get_timestamp_period()),
        }
    }

    fn writes(&self) -> wgpu::ComputePassTimestampWrites<'_> {
        wgpu::ComputePassTimestampWrites {
            query_set: &self.queries,
            beginning_of_pass_write_index: Some(0),
            end_of_pass_write_index: Some(1),
        }
    }

    fn resolve(&self, encoder: &mut wgpu::CommandEncoder) {
        encoder.resolve_query_set(&self.queries, 0..2, &self.resolved, 0);
        encoder.copy_buffer_to_buffer(&self.resolved, 0, &self.read, 0, 16);
    }

    /// The time between the two timestamps of the pass that has finished.
    fn read(&self, device: &Device) -> Result<Duration> {
        let ticks: [u64; 2] = device.read(&self.read, 16, "the timestamps", |view| {
            bytemuck::pod_read_unaligned(&view[..16])
        })?;
        let ns = ticks[1].saturating_sub(ticks[0]) as f64 * self.period;
        Ok(Duration::from_secs_f64(ns / 1e9))
    }
}

/// One compute pass: a workgroup per [`TILE`] invocations (segments or queries), writing
/// device timestamps at its start and end when asked.
fn dispatch(
    encoder: &mut wgpu::CommandEncoder,
    pipeline: &wgpu::ComputePipeline,
    group: &wgpu::BindGroup,
    invocations: usize,
    timestamp_writes: Option<wgpu::ComputePassTimestampWrites<'_>>,
) {
    let workgroups = ((invocations as u32).div_ceil(TILE), 1);
    dispatch_timed(encoder, pipeline, group, workgroups, timestamp_writes);
}
