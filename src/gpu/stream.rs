//! The stream of chunks in flight: each chunk packed, uploaded and dispatched while the
//! previous one runs, then read back into the caller's [`Sink`] in order (two slots, two
//! chunks in flight); and the kernel alone, timed for benchmarks.

use std::sync::mpsc;
use std::time::{Duration, Instant};

use super::buffers::{
    Slot, SlotPool, SlotSizes, Transfer, output_bytes, prepare, table_buffer, upload,
};
use super::device::Device;
use super::layout::{Chunk, TILE};
use super::pipelines::{Kernel, Pipelines, Shape};
use super::plan::{Budget, plan};
use crate::curves::Curves;
use crate::error::{Error, Result};
use crate::samples::{ChunkOut, Sink};
use crate::sampling::{Derivatives, Layout, Sampling};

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

/// A chunk submitted and not yet read back.
struct InFlight {
    chunk: Chunk,
    submission: wgpu::SubmissionIndex,
    mapped: mpsc::Receiver<Result<(), wgpu::BufferAsyncError>>,
    bytes: u64,
}

/// What one call evaluates: the layout, the per-segment count, and the chunks.
struct Job {
    layout: Layout,
    per: u32,
    chunks: Vec<Chunk>,
}

impl Context<'_> {
    /// The layout of `curves` under `sampling` and the chunks it is cut into on this device.
    fn job(&self, curves: &Curves, sampling: &Sampling, derivatives: Derivatives) -> Result<Job> {
        curves.check_f32()?;
        let layout = Layout::new(curves, sampling, derivatives)?;
        let Sampling::PerSegment(per) = *sampling;
        let budget = Budget::for_limits(
            &self.device.limits,
            self.settings.max_chunk_bytes,
            curves.dim(),
            per,
        )?;
        let chunks = plan(curves, per as usize, &layout.offsets, budget);
        Ok(Job {
            layout,
            per,
            chunks,
        })
    }

    fn pipeline(
        &self,
        kernel: Kernel,
        dim: usize,
        per: u32,
        derivatives: bool,
    ) -> Result<wgpu::ComputePipeline> {
        let shape = self.settings.shape;
        self.pipelines
            .get(self.device, shape, kernel, dim, per, derivatives)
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
        let dim = curves.dim();
        let first = derivatives.first();
        sink.begin(&job.layout)?;
        let mut timings = Timings {
            chunks: job.chunks.len(),
            chunk_bytes: output_bytes(&job.chunks, dim),
            ..Timings::default()
        };
        if job.chunks.is_empty() {
            return Ok(timings);
        }
        let pipeline = self.pipeline(Kernel::Eval, dim, job.per, first)?;
        let mut slots = self.pool.take(self.device);
        let result = self.device.scoped("evaluating", || {
            let table = table_buffer(self.device, job.per);
            let groups: Vec<wgpu::BindGroup> = slots
                .iter_mut()
                .map(|slot| self.prepare(slot, &table, &job.chunks, dim, first))
                .collect();
            let mut in_flight: [Option<InFlight>; 2] = [None, None];
            let count = job.chunks.len();
            for (i, chunk) in job.chunks.into_iter().enumerate() {
                let at = i % 2;
                if let Some(f) = in_flight[at].take() {
                    self.finish(&slots[at], f, first, dim, &mut timings, sink)?;
                }
                let up = upload(
                    self.device,
                    self.settings.transfer,
                    &mut slots[at],
                    curves,
                    &chunk,
                )?;
                timings.pack += up.pack;
                timings.upload += up.copy;
                in_flight[at] =
                    Some(self.submit(&slots[at], &groups[at], &pipeline, chunk, first, dim));
            }
            // Chunk i went to slot i % 2: the older of the last two is in slot count % 2.
            for at in [count % 2, (count + 1) % 2] {
                if let Some(f) = in_flight[at].take() {
                    self.finish(&slots[at], f, first, dim, &mut timings, sink)?;
                }
            }
            Ok(())
        });
        self.pool.give_back(slots, result.is_ok());
        result.map(|()| timings)
    }

    fn prepare(
        &self,
        slot: &mut Slot,
        table: &wgpu::Buffer,
        chunks: &[Chunk],
        dim: usize,
        derivatives: bool,
    ) -> wgpu::BindGroup {
        let sizes = SlotSizes::for_chunks(chunks, dim, derivatives);
        let (layout, transfer) = (&self.pipelines.layout, self.settings.transfer);
        prepare(self.device, layout, transfer, slot, table, sizes)
    }

    /// Dispatches one uploaded chunk (and its copies to staging), then asks for its
    /// results to be mapped.
    fn submit(
        &self,
        slot: &Slot,
        group: &wgpu::BindGroup,
        pipeline: &wgpu::ComputePipeline,
        chunk: Chunk,
        derivatives: bool,
        dim: usize,
    ) -> InFlight {
        let bytes = (chunk.samples.len() * dim * 4) as u64;
        let mut encoder =
            self.device
                .device
                .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                    label: Some("eval"),
                });
        dispatch(&mut encoder, pipeline, group, &chunk);
        if let Some((a, b)) = &slot.staging {
            encoder.copy_buffer_to_buffer(slot.points.get(), 0, a.get(), 0, bytes);
            if derivatives {
                encoder.copy_buffer_to_buffer(slot.derivatives.get(), 0, b.get(), 0, bytes);
            }
        }
        let submission = self.device.queue.submit([encoder.finish()]);
        let (tx, rx) = mpsc::channel();
        let (points, derivs) = slot.readback();
        let count = if derivatives { 2 } else { 1 };
        for buffer in [points, derivs].into_iter().take(count) {
            let tx = tx.clone();
            buffer.map_async(wgpu::MapMode::Read, ..bytes, move |r| {
                let _ = tx.send(r);
            });
        }
        InFlight {
            chunk,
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
        derivatives: bool,
        dim: usize,
        timings: &mut Timings,
        sink: &mut (impl Sink + ?Sized),
    ) -> Result<()> {
        let bound = self.device.wait_bound;
        let t = Instant::now();
        self.device.wait(f.submission)?;
        timings.wait += t.elapsed();
        for _ in 0..1 + usize::from(derivatives) {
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
        let (points, derivs) = slot.readback();
        let floats = f.chunk.samples.len() * dim;
        {
            let view = |b: &wgpu::Buffer| {
                b.get_mapped_range(..f.bytes)
                    .map_err(|e| Error::gpu_from("reading results back", e))
            };
            let pview = view(points)?;
            let dview = if derivatives {
                Some(view(derivs)?)
            } else {
                None
            };
            sink.chunk(&ChunkOut {
                samples: f.chunk.samples.clone(),
                points: &bytemuck::cast_slice(&pview)[..floats],
                derivatives: dview.as_ref().map(|v| &bytemuck::cast_slice(v)[..floats]),
            })?;
        }
        points.unmap();
        if derivatives {
            derivs.unmap();
        }
        timings.readback += t.elapsed();
        Ok(())
    }

    /// Times `kernel` alone, on control data already uploaded and without derivatives:
    /// the summed wall time of each chunk's dispatch, from submit to completion.
    pub(crate) fn time_kernel(
        &self,
        curves: &Curves,
        sampling: &Sampling,
        kernel: Kernel,
    ) -> Result<Duration> {
        let job = self.job(curves, sampling, Derivatives::None)?;
        let dim = curves.dim();
        let pipeline = self.pipeline(kernel, dim, job.per, false)?;
        let mut slots = self.pool.take(self.device);
        let result = self.device.scoped("timing the kernel", || {
            let table = table_buffer(self.device, job.per);
            let slot = &mut slots[0];
            let group = self.prepare(slot, &table, &job.chunks, dim, false);
            let mut total = Duration::ZERO;
            for chunk in &job.chunks {
                upload(self.device, self.settings.transfer, slot, curves, chunk)?;
                self.device.wait(self.device.queue.submit([]))?;
                let mut encoder =
                    self.device
                        .device
                        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                            label: Some("timed"),
                        });
                dispatch(&mut encoder, &pipeline, &group, chunk);
                let command = encoder.finish();
                let t = Instant::now();
                let submission = self.device.queue.submit([command]);
                self.device.wait(submission)?;
                total += t.elapsed();
            }
            Ok(total)
        });
        self.pool.give_back(slots, result.is_ok());
        result
    }
}

/// One compute pass over a chunk: a workgroup per [`TILE`] segments.
fn dispatch(
    encoder: &mut wgpu::CommandEncoder,
    pipeline: &wgpu::ComputePipeline,
    group: &wgpu::BindGroup,
    chunk: &Chunk,
) {
    let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
        label: Some("eval"),
        timestamp_writes: None,
    });
    pass.set_pipeline(pipeline);
    pass.set_bind_group(0, group, &[]);
    pass.dispatch_workgroups((chunk.segments as u32).div_ceil(TILE), 1, 1);
}
