//! GPU evaluation: the pipelines, chunking past the device's limits, dispatch, and
//! readback into the caller's memory, two chunks in flight.

use std::collections::HashMap;
use std::sync::Mutex;
use std::sync::mpsc;
use std::time::{Duration, Instant};

use super::device::{Gpu, one_line};
use super::layout::{
    Chunk, LAST_SEGMENT, Params, SegmentEntry, TILE, node_floats, node_vec4s, pack, plan,
};
use crate::basis::table;
use crate::curves::Curves;
use crate::error::{Error, Result};
use crate::samples::{ChunkOut, Samples, sample_offsets};

/// The kernel source (`shaders/eval.wgsl`), without its prelude.
const SHADER: &str = include_str!("../../shaders/eval.wgsl");

/// The kernel for points of `dim` coordinates: `shaders/eval.wgsl` after a prelude that
/// fixes what WGSL cannot choose by override constant. `Vec`, a point's type, keeps the
/// arithmetic to `dim` components without relying on the driver to drop unused ones;
/// `Element` is the output's element type, one vector store per sample (three
/// scalar stores for dim 3, whose vec3 array elements would be padded to 16 bytes);
/// `NODE_VEC4S` is the node record's size, and `head`/`tail` read a point and a slope out
/// of its vec4s.
pub fn shader(dim: usize) -> String {
    let (vec, head, tail, element, elements, pick) = match dim {
        1 => ("f32", "v.x", "v.z", "f32", 1, "v"),
        2 => ("vec2<f32>", "v.xy", "v.zw", "vec2<f32>", 1, "v"),
        3 => ("vec3<f32>", "v.xyz", "v.xyz", "f32", 3, "v[c]"),
        _ => ("vec4<f32>", "v", "v", "vec4<f32>", 1, "v"),
    };
    format!(
        "// Prelude for dim {dim}, written by shader() in src/gpu/eval.rs.\n\
         const DIM: u32 = {dim}u;\n\
         const NODE_VEC4S: u32 = {vec4s}u;\n\
         alias Vec = {vec};\n\
         fn head(v: vec4<f32>) -> Vec {{ return {head}; }}\n\
         fn tail(v: vec4<f32>) -> Vec {{ return {tail}; }}\n\
         alias Element = {element};\n\
         const ELEMENTS: u32 = {elements}u;\n\
         fn element(v: Vec, c: u32) -> Element {{ return {pick}; }}\n\n{SHADER}",
        vec4s = node_vec4s(dim),
    )
}

/// Which kernel of `shaders/eval.wgsl` to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Kernel {
    /// The Hermite evaluation.
    Eval,
    /// The same stores with no loads or arithmetic (a ceiling for benchmarks).
    StoreOnly,
}

/// How the kernel's invocations map onto samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Shape {
    /// `eval`: a workgroup stages 64 segments, then neighbouring invocations write
    /// neighbouring samples (coalesced stores, what real GPUs want).
    Tiles,
    /// `eval_lanes`: one invocation per segment looping over its samples (fastest where
    /// the "GPU" is a CPU's SIMD lanes, as on lavapipe).
    Lanes,
}

impl Shape {
    /// The shape for an adapter: lanes on CPU adapters, tiles elsewhere; `HERMITE_KERNEL`
    /// (`tiles` or `lanes`) overrides.
    pub fn for_adapter(info: &wgpu::AdapterInfo) -> Self {
        match std::env::var("HERMITE_KERNEL").as_deref() {
            Ok("tiles") => Shape::Tiles,
            Ok("lanes") => Shape::Lanes,
            _ if info.device_type == wgpu::DeviceType::Cpu => Shape::Lanes,
            _ => Shape::Tiles,
        }
    }

    fn entry_point(self, kernel: Kernel) -> &'static str {
        match (self, kernel) {
            (Shape::Tiles, Kernel::Eval) => "eval",
            (Shape::Tiles, Kernel::StoreOnly) => "store_only",
            (Shape::Lanes, Kernel::Eval) => "eval_lanes",
            (Shape::Lanes, Kernel::StoreOnly) => "store_only_lanes",
        }
    }
}

/// A pipeline's entry point, dim (its shader module) and override constants (S,
/// derivatives).
type PipelineKey = (&'static str, usize, u32, bool);

/// The bind group layout, one shader module per dim and one pipeline per (kernel, dim, S,
/// derivatives), made on first use.
pub(crate) struct Kernels {
    modules: Mutex<HashMap<usize, wgpu::ShaderModule>>,
    layout: wgpu::BindGroupLayout,
    pipeline_layout: wgpu::PipelineLayout,
    pipelines: Mutex<HashMap<PipelineKey, wgpu::ComputePipeline>>,
    slots: Mutex<Vec<Slot>>,
}

impl Kernels {
    pub(crate) fn new(device: &wgpu::Device) -> Result<Self> {
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let entry = |binding, ty| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::COMPUTE,
            ty: wgpu::BindingType::Buffer {
                ty,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let storage = |read_only| wgpu::BufferBindingType::Storage { read_only };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("eval"),
            entries: &[
                entry(0, wgpu::BufferBindingType::Uniform),
                entry(1, storage(true)),
                entry(2, storage(true)),
                entry(3, storage(true)),
                entry(4, storage(false)),
                entry(5, storage(false)),
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("eval"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(Error::Gpu(format!(
                "the bind group layout: {}",
                one_line(e)
            )));
        }
        Ok(Kernels {
            modules: Mutex::default(),
            layout,
            pipeline_layout,
            pipelines: Mutex::default(),
            slots: Mutex::default(),
        })
    }
}

/// One chunk's buffers on the device, reused from call to call.
struct Slot {
    params: wgpu::Buffer,
    nodes: Buffer,
    segments: Buffer,
    points: Buffer,
    derivatives: Buffer,
    /// Readback copies, when storage buffers cannot be mapped directly.
    staging: Option<(Buffer, Buffer)>,
    packed_nodes: Vec<f32>,
    packed_segments: Vec<SegmentEntry>,
}

/// A buffer that grows to the largest size asked of it.
#[derive(Default)]
struct Buffer(Option<wgpu::Buffer>);

impl Buffer {
    fn at_least(
        &mut self,
        device: &wgpu::Device,
        bytes: u64,
        usage: wgpu::BufferUsages,
        label: &str,
    ) -> &wgpu::Buffer {
        let bytes = bytes.max(16).next_multiple_of(16);
        if self
            .0
            .as_ref()
            .is_none_or(|b| b.size() < bytes || b.usage() != usage)
        {
            self.0 = Some(device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: bytes,
                usage,
                mapped_at_creation: false,
            }));
        }
        self.0.as_ref().expect("just made")
    }

    fn get(&self) -> &wgpu::Buffer {
        self.0.as_ref().expect("sized before use")
    }
}

/// Where the time of a GPU evaluation went (CPU-side wall time of each phase; with two
/// chunks in flight the device works while the CPU packs and copies).
#[derive(Debug, Clone, Copy, Default)]
pub struct Timings {
    /// Packing control data into f32 tables.
    pub pack: Duration,
    /// Handing the tables to the queue.
    pub upload: Duration,
    /// Waiting for the device to finish.
    pub wait: Duration,
    /// Reading mapped results into the caller's memory.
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

impl Gpu {
    /// Limits the bytes of one output binding (and so the chunk size) below the device's,
    /// to exercise chunking with small batches or to measure other chunk sizes (`hermite
    /// bench --chunk-mib`). `None` restores the device's limit.
    ///
    /// On lavapipe, smaller chunks (results still in cache when they are copied out) help
    /// most where results land in fresh memory: 32 MiB made a 19 M-sample `hermite eval`
    /// 20 % faster with half the peak memory. In steady state they were 2–6 % slower (32 MiB)
    /// or, at 8 MiB, faster on a quiet machine and slower on a busy one, and they lower the
    /// benchmark's ceiling ratios; README "Performance" has the figures.
    pub fn set_max_chunk_bytes(&mut self, bytes: Option<u64>) {
        self.max_chunk_bytes = bytes;
    }

    /// The kernel shape in use (see [`Shape::for_adapter`]).
    pub fn shape(&self) -> Shape {
        self.shape
    }

    /// Chooses the kernel shape (both give the same results).
    pub fn set_shape(&mut self, shape: Shape) {
        self.shape = shape;
    }

    /// The chunks `curves` is cut into on this device (see [`plan`]), refusing sample
    /// counts that cannot fit one chunk.
    fn chunks(&self, curves: &Curves, samples_per_segment: u32) -> Result<Vec<Chunk>> {
        let dim = curves.dim() as u64;
        let device = self
            .limits
            .max_storage_buffer_binding_size
            .min(self.limits.max_buffer_size)
            .min(u64::from(u32::MAX));
        let binding = device.min(self.max_chunk_bytes.unwrap_or(u64::MAX));
        let samples = (binding / (4 * dim)) as usize;
        let nodes = (binding / (4 * node_floats(dim as usize) as u64)) as usize;
        let workgroups = u64::from(self.limits.max_compute_workgroups_per_dimension);
        let entry = size_of::<SegmentEntry>() as u64;
        let segments = (workgroups * u64::from(TILE)).min(binding / entry) as usize;
        let per = samples_per_segment as usize;
        // One segment (with its spline's final sample) must fit a chunk.
        if per + 1 > samples
            || nodes < 2
            || segments < 1
            || table_bytes(samples_per_segment) > device
        {
            return Err(Error::Invalid(format!(
                "{samples_per_segment} samples per segment do not fit one GPU chunk of {binding} bytes"
            )));
        }
        let offsets = sample_offsets(curves, samples_per_segment)?;
        Ok(plan(curves, per, &offsets, samples, nodes, segments))
    }

    fn pipeline(
        &self,
        kernel: Kernel,
        dim: usize,
        per: u32,
        derivatives: bool,
    ) -> Result<wgpu::ComputePipeline> {
        let entry = self.shape.entry_point(kernel);
        let mut cache = self
            .kernels
            .pipelines
            .lock()
            .unwrap_or_else(|p| p.into_inner());
        if let Some(p) = cache.get(&(entry, dim, per, derivatives)) {
            return Ok(p.clone());
        }
        let constants = [
            ("SAMPLES", f64::from(per)),
            ("DERIVATIVES", f64::from(u8::from(derivatives))),
        ];
        let pipeline = self.scoped("creating the pipeline", || {
            let mut modules = self
                .kernels
                .modules
                .lock()
                .unwrap_or_else(|p| p.into_inner());
            let module = modules.entry(dim).or_insert_with(|| {
                self.device
                    .create_shader_module(wgpu::ShaderModuleDescriptor {
                        label: Some("eval.wgsl"),
                        source: wgpu::ShaderSource::Wgsl(shader(dim).into()),
                    })
            });
            Ok(self
                .device
                .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some("eval"),
                    layout: Some(&self.kernels.pipeline_layout),
                    module,
                    entry_point: Some(entry),
                    compilation_options: wgpu::PipelineCompilationOptions {
                        constants: &constants,
                        zero_initialize_workgroup_memory: false,
                    },
                    cache: None,
                }))
        })?;
        cache.insert((entry, dim, per, derivatives), pipeline.clone());
        Ok(pipeline)
    }

    /// Samples every spline on the GPU into memory laid out as the CPU path's.
    pub fn evaluate(
        &self,
        curves: &Curves,
        samples_per_segment: u32,
        derivatives: bool,
    ) -> Result<Samples> {
        let mut out = Samples::zeroed(curves, samples_per_segment, derivatives)?;
        self.evaluate_chunks(
            curves,
            samples_per_segment,
            derivatives,
            Kernel::Eval,
            |c| {
                out.store(&c);
                Ok(())
            },
        )?;
        Ok(out)
    }

    /// Samples every spline on the GPU, handing each chunk's results to `sink` in order,
    /// so that memory stays bounded by the chunk size whatever the total.
    pub fn evaluate_chunks(
        &self,
        curves: &Curves,
        samples_per_segment: u32,
        derivatives: bool,
        kernel: Kernel,
        mut sink: impl FnMut(ChunkOut<'_>) -> Result<()>,
    ) -> Result<Timings> {
        curves.check_f32()?;
        let dim = curves.dim();
        let chunks = self.chunks(curves, samples_per_segment)?;
        let mut timings = Timings {
            chunks: chunks.len(),
            chunk_bytes: output_bytes(&chunks, dim),
            ..Timings::default()
        };
        if chunks.is_empty() {
            return Ok(timings);
        }
        let pipeline = self.pipeline(kernel, dim, samples_per_segment, derivatives)?;
        let mut slots = self.take_slots();
        let result = self.scoped("evaluating", || {
            let table_buffer = self.table_buffer(samples_per_segment);
            let groups: Vec<wgpu::BindGroup> = slots
                .iter_mut()
                .map(|slot| self.prepare(slot, &table_buffer, &chunks, dim, derivatives))
                .collect();
            let mut in_flight: [Option<InFlight>; 2] = [None, None];
            let count = chunks.len();
            for (i, chunk) in chunks.into_iter().enumerate() {
                let at = i % 2;
                if let Some(f) = in_flight[at].take() {
                    self.finish(&slots[at], f, derivatives, dim, &mut timings, &mut sink)?;
                }
                let f = self.submit(
                    &mut slots[at],
                    &groups[at],
                    &pipeline,
                    chunk,
                    curves,
                    derivatives,
                    dim,
                    &mut timings,
                )?;
                in_flight[at] = Some(f);
            }
            // Chunk i went to slot i % 2: the older of the last two is in slot count % 2.
            for at in [count % 2, (count + 1) % 2] {
                if let Some(f) = in_flight[at].take() {
                    self.finish(&slots[at], f, derivatives, dim, &mut timings, &mut sink)?;
                }
            }
            Ok(())
        });
        self.return_slots(slots, result.is_ok());
        result.map(|()| timings)
    }

    /// The basis table for S samples per segment (read by the tiles kernel).
    fn table_buffer(&self, samples_per_segment: u32) -> wgpu::Buffer {
        let buffer = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("bases"),
            size: table_bytes(samples_per_segment),
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let table = table(samples_per_segment);
        self.queue
            .write_buffer(&buffer, 0, bytemuck::cast_slice(&table));
        buffer
    }

    fn take_slots(&self) -> Vec<Slot> {
        let mut pool = self.kernels.slots.lock().unwrap_or_else(|p| p.into_inner());
        let mut slots: Vec<Slot> = (0..2).filter_map(|_| pool.pop()).collect();
        while slots.len() < 2 {
            slots.push(Slot {
                params: self.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("params"),
                    size: size_of::<Params>() as u64,
                    usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                }),
                nodes: Buffer::default(),
                segments: Buffer::default(),
                points: Buffer::default(),
                derivatives: Buffer::default(),
                staging: None,
                packed_nodes: Vec::new(),
                packed_segments: Vec::new(),
            });
        }
        slots
    }

    /// Slots go back to the pool for the next call, unless the call failed (their
    /// buffers may still be mapped or in use).
    fn return_slots(&self, slots: Vec<Slot>, ok: bool) {
        if ok {
            self.kernels
                .slots
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .extend(slots);
        }
    }

    /// Sizes a slot's buffers for the largest of this call's chunks and binds them.
    fn prepare(
        &self,
        slot: &mut Slot,
        table: &wgpu::Buffer,
        chunks: &[Chunk],
        dim: usize,
        derivatives: bool,
    ) -> wgpu::BindGroup {
        use wgpu::BufferUsages as U;
        let largest = |f: fn(&Chunk) -> usize| chunks.iter().map(f).max().unwrap_or(0) as u64;
        let out_bytes = output_bytes(chunks, dim);
        let node_bytes = largest(|c| c.nodes.len()) * 4 * node_floats(dim) as u64;
        let segment_bytes = largest(|c| c.segments) * size_of::<SegmentEntry>() as u64;
        let d = &self.device;
        let read = if self.mappable_storage {
            U::STORAGE | U::MAP_WRITE
        } else {
            U::STORAGE | U::COPY_DST
        };
        let out = if self.mappable_storage {
            U::STORAGE | U::MAP_READ
        } else {
            U::STORAGE | U::COPY_SRC
        };
        slot.nodes.at_least(d, node_bytes, read, "nodes");
        slot.segments.at_least(d, segment_bytes, read, "segments");
        slot.points.at_least(d, out_bytes, out, "points");
        slot.derivatives.at_least(
            d,
            if derivatives { out_bytes } else { 16 },
            out,
            "derivatives",
        );
        if self.mappable_storage {
            slot.staging = None;
        } else {
            let (a, b) = slot.staging.get_or_insert_with(Default::default);
            a.at_least(d, out_bytes, U::MAP_READ | U::COPY_DST, "points readback");
            b.at_least(
                d,
                if derivatives { out_bytes } else { 16 },
                U::MAP_READ | U::COPY_DST,
                "derivatives readback",
            );
        }
        d.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("eval"),
            layout: &self.kernels.layout,
            entries: &[
                bind(0, &slot.params),
                bind(1, slot.nodes.get()),
                bind(2, slot.segments.get()),
                bind(3, table),
                bind(4, slot.points.get()),
                bind(5, slot.derivatives.get()),
            ],
        })
    }

    /// Packs, uploads and dispatches one chunk, then asks for its results to be mapped.
    #[expect(
        clippy::too_many_arguments,
        reason = "one chunk's whole context; private"
    )]
    fn submit(
        &self,
        slot: &mut Slot,
        group: &wgpu::BindGroup,
        pipeline: &wgpu::ComputePipeline,
        chunk: Chunk,
        curves: &Curves,
        derivatives: bool,
        dim: usize,
        timings: &mut Timings,
    ) -> Result<InFlight> {
        self.upload(slot, curves, &chunk, timings)?;
        let bytes = (chunk.samples.len() * dim * 4) as u64;
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("eval"),
            });
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("eval"),
                timestamp_writes: None,
            });
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, group, &[]);
            pass.dispatch_workgroups((chunk.segments as u32).div_ceil(TILE), 1, 1);
        }
        if let Some((a, b)) = &slot.staging {
            encoder.copy_buffer_to_buffer(slot.points.get(), 0, a.get(), 0, bytes);
            if derivatives {
                encoder.copy_buffer_to_buffer(slot.derivatives.get(), 0, b.get(), 0, bytes);
            }
        }
        let submission = self.queue.submit([encoder.finish()]);
        let (tx, rx) = mpsc::channel();
        let (points, derivs) = readback(slot);
        let count = if derivatives { 2 } else { 1 };
        for buffer in [points, derivs].into_iter().take(count) {
            let tx = tx.clone();
            buffer.map_async(wgpu::MapMode::Read, ..bytes, move |r| {
                let _ = tx.send(r);
            });
        }
        Ok(InFlight {
            chunk,
            submission,
            mapped: rx,
            bytes,
        })
    }

    /// Packs a chunk's control data into the slot's vectors and hands it to its node and
    /// segment tables: copied into the mapped buffers on unified memory, else through the
    /// queue (which copies twice: into its staging memory, then into the buffer).
    fn upload(
        &self,
        slot: &mut Slot,
        curves: &Curves,
        chunk: &Chunk,
        timings: &mut Timings,
    ) -> Result<()> {
        let params = Params {
            segments: chunk.segments as u32,
            _pad: [0; 3],
        };
        self.queue
            .write_buffer(&slot.params, 0, bytemuck::bytes_of(&params));
        let node_len = chunk.nodes.len() * node_floats(curves.dim());
        let node_bytes = (node_len * 4) as u64;
        let segment_bytes = (chunk.segments * size_of::<SegmentEntry>()) as u64;
        let (nodes, segments) = (slot.nodes.get(), slot.segments.get());
        let t = Instant::now();
        slot.packed_nodes.resize(node_len, 0.0);
        slot.packed_segments.resize(chunk.segments, [0; 2]);
        pack(
            curves,
            chunk,
            &mut slot.packed_nodes,
            &mut slot.packed_segments,
        );
        timings.pack += t.elapsed();
        let t = Instant::now();
        if self.mappable_storage {
            self.map_for_upload([(nodes, node_bytes), (segments, segment_bytes)])?;
            // wgpu's mapped views are write-only (they may be write-combined memory).
            for (buffer, bytes, data) in [
                (nodes, node_bytes, bytemuck::cast_slice(&slot.packed_nodes)),
                (
                    segments,
                    segment_bytes,
                    bytemuck::cast_slice(&slot.packed_segments),
                ),
            ] {
                let mut view = buffer
                    .get_mapped_range_mut(..bytes)
                    .map_err(|e| Error::Gpu(one_line(e)))?;
                view.copy_from_slice(data);
                drop(view);
                buffer.unmap();
            }
        } else {
            self.queue
                .write_buffer(nodes, 0, bytemuck::cast_slice(&slot.packed_nodes));
            self.queue
                .write_buffer(segments, 0, bytemuck::cast_slice(&slot.packed_segments));
        }
        timings.upload += t.elapsed();
        Ok(())
    }

    /// Maps idle buffers (their slot's last chunk was read back) for writing: the maps
    /// complete on the next poll.
    fn map_for_upload(&self, buffers: [(&wgpu::Buffer, u64); 2]) -> Result<()> {
        let (tx, rx) = mpsc::channel();
        for (buffer, bytes) in buffers {
            let tx = tx.clone();
            buffer.map_async(wgpu::MapMode::Write, ..bytes, move |r| {
                let _ = tx.send(r);
            });
        }
        let started = Instant::now();
        let mut ready = 0;
        while ready < buffers.len() {
            let _ = self.device.poll(wgpu::PollType::Poll);
            match rx.try_recv() {
                Ok(Ok(())) => ready += 1,
                Ok(Err(e)) => {
                    return Err(Error::Gpu(format!("mapping for upload: {}", one_line(e))));
                }
                Err(_) if started.elapsed() > self.wait_bound => {
                    return Err(Error::Gpu(format!(
                        "mapping for upload did not finish within {:?}",
                        self.wait_bound
                    )));
                }
                Err(_) => std::thread::yield_now(),
            }
        }
        Ok(())
    }

    /// Waits for a chunk, hands its mapped results to `sink`, and unmaps.
    fn finish(
        &self,
        slot: &Slot,
        f: InFlight,
        derivatives: bool,
        dim: usize,
        timings: &mut Timings,
        sink: &mut impl FnMut(ChunkOut<'_>) -> Result<()>,
    ) -> Result<()> {
        let t = Instant::now();
        self.wait(f.submission)?;
        timings.wait += t.elapsed();
        for _ in 0..1 + usize::from(derivatives) {
            // Another thread's poll may be the one that runs this map's callback: wait for
            // it, within the bound, rather than assume it has already run.
            match f.mapped.recv_timeout(self.wait_bound) {
                Ok(Ok(())) => {}
                Ok(Err(e)) => {
                    return Err(Error::Gpu(format!("reading results back: {}", one_line(e))));
                }
                Err(_) => {
                    return Err(Error::Gpu(
                        "reading results back: the mapping never completed".into(),
                    ));
                }
            }
        }
        let t = Instant::now();
        let (points, derivs) = readback(slot);
        let floats = f.chunk.samples.len() * dim;
        {
            let view = points
                .get_mapped_range(..f.bytes)
                .map_err(|e| Error::Gpu(one_line(e)))?;
            let dview = if derivatives {
                Some(
                    derivs
                        .get_mapped_range(..f.bytes)
                        .map_err(|e| Error::Gpu(one_line(e)))?,
                )
            } else {
                None
            };
            let p: &[f32] = bytemuck::cast_slice(&view);
            sink(ChunkOut {
                samples: f.chunk.samples.clone(),
                points: &p[..floats],
                derivatives: dview
                    .as_ref()
                    .map(|v| &bytemuck::cast_slice::<u8, f32>(v)[..floats]),
            })?;
        }
        points.unmap();
        if derivatives {
            derivs.unmap();
        }
        timings.readback += t.elapsed();
        Ok(())
    }

    /// Times the kernel alone (on control data already uploaded): the summed device time
    /// of each chunk's dispatch, from submit to completion.
    pub fn time_kernel(
        &self,
        curves: &Curves,
        samples_per_segment: u32,
        derivatives: bool,
        kernel: Kernel,
    ) -> Result<Duration> {
        curves.check_f32()?;
        let dim = curves.dim();
        let chunks = self.chunks(curves, samples_per_segment)?;
        let pipeline = self.pipeline(kernel, dim, samples_per_segment, derivatives)?;
        let mut slots = self.take_slots();
        let result = self.scoped("timing the kernel", || {
            let table_buffer = self.table_buffer(samples_per_segment);
            let slot = &mut slots[0];
            let group = self.prepare(slot, &table_buffer, &chunks, dim, derivatives);
            let mut total = Duration::ZERO;
            for chunk in &chunks {
                self.upload(slot, curves, chunk, &mut Timings::default())?;
                self.wait(self.queue.submit([]))?;
                let mut encoder =
                    self.device
                        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                            label: Some("timed"),
                        });
                {
                    let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                        label: Some("timed"),
                        timestamp_writes: None,
                    });
                    pass.set_pipeline(&pipeline);
                    pass.set_bind_group(0, &group, &[]);
                    pass.dispatch_workgroups((chunk.segments as u32).div_ceil(TILE), 1, 1);
                }
                let command = encoder.finish();
                let t = Instant::now();
                let submission = self.queue.submit([command]);
                self.wait(submission)?;
                total += t.elapsed();
            }
            Ok(total)
        });
        self.return_slots(slots, result.is_ok());
        result
    }
}

/// Copies `src` into `dst` on every core: one thread cannot saturate memory bandwidth.
/// A bind group entry for a whole buffer.
fn bind(binding: u32, buffer: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
    wgpu::BindGroupEntry {
        binding,
        resource: buffer.as_entire_binding(),
    }
}

/// The buffers a slot's results are mapped from.
fn readback(slot: &Slot) -> (&wgpu::Buffer, &wgpu::Buffer) {
    match &slot.staging {
        Some((a, b)) => (a.get(), b.get()),
        None => (slot.points.get(), slot.derivatives.get()),
    }
}

/// Bytes of the largest chunk's positions (a slot's output buffers are sized for it).
fn output_bytes(chunks: &[Chunk], dim: usize) -> u64 {
    chunks.iter().map(|c| c.samples.len()).max().unwrap_or(0) as u64 * 4 * dim as u64
}

/// Bytes of the basis table for S samples per segment: two vec4 per parameter.
fn table_bytes(samples_per_segment: u32) -> u64 {
    (u64::from(samples_per_segment) + 1) * 32
}

const _: () = assert!(
    LAST_SEGMENT == 1 << 31,
    "LAST_SEGMENT must match the WGSL constant"
);
