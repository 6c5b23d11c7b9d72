//! The device memory of an evaluation: buffers that grow to the largest size asked of
//! them, one [`Slot`] of them per chunk in flight (pooled from call to call), and the two
//! ways data crosses to the device and back ([`Transfer`]).

use std::sync::{Mutex, mpsc};
use web_time::Instant;

use super::device::Device;
use super::layout::{
    AtChunk, Chunk, EvalParams, Knot, Query, SegmentEntry, node_floats, pack, pack_at,
    query_entries,
};
use crate::curves::Curves;
use crate::error::{Error, Result};
use crate::sampling::{Derivatives, Extrapolate, Parameters};

/// How control data reaches the device and results come back.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Transfer {
    /// The storage buffers themselves are mapped: tables copied straight in, results read
    /// straight out. Needs `MAPPABLE_PRIMARY_BUFFERS` on a device sharing the host's
    /// memory (lavapipe, integrated GPUs).
    Mapped,
    /// The path of discrete GPUs: tables through `Queue::write_buffer`, results copied on
    /// the device into `MAP_READ` staging buffers and mapped there.
    Staging,
}

impl Transfer {
    /// `mapped` or `staging`.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "mapped" => Some(Transfer::Mapped),
            "staging" => Some(Transfer::Staging),
            _ => None,
        }
    }
}

/// A buffer that grows to the largest size asked of it.
#[derive(Default)]
pub(crate) struct Buffer(Option<wgpu::Buffer>);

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

    pub(crate) fn get(&self) -> &wgpu::Buffer {
        self.0.as_ref().expect("sized before use")
    }
}

/// One chunk's buffers on the device, and the host vectors its tables are packed into.
pub(crate) struct Slot {
    params: wgpu::Buffer,
    /// The kernel's three read-only tables (bindings 1 to 3): nodes, segments and bases
    /// for `eval`; nodes, knots and queries for `at`.
    inputs: [Buffer; 3],
    /// Positions, first and second derivatives (unused ones stay 16 bytes).
    pub(crate) outputs: [Buffer; 3],
    /// Readback copies of the outputs, for [`Transfer::Staging`].
    pub(crate) staging: Option<[Buffer; 3]>,
    /// The tables as packed on the host, 32-bit words, before [`upload`].
    pub(crate) packed: [Vec<u32>; 3],
}

impl Slot {
    /// The buffer output `i` is mapped from: its staging copy, or the output itself.
    pub(crate) fn readback(&self, i: usize) -> &wgpu::Buffer {
        match &self.staging {
            Some(copies) => copies[i].get(),
            None => self.outputs[i].get(),
        }
    }
}

/// Slots kept from call to call, so that steady-state evaluation allocates nothing.
#[derive(Default)]
pub(crate) struct SlotPool(Mutex<Vec<Slot>>);

impl SlotPool {
    /// Two slots (two chunks in flight), reused where the pool has them.
    pub(crate) fn take(&self, device: &Device) -> Vec<Slot> {
        let mut pool = self.0.lock().unwrap_or_else(|p| p.into_inner());
        let mut slots: Vec<Slot> = (0..2).filter_map(|_| pool.pop()).collect();
        while slots.len() < 2 {
            slots.push(Slot {
                params: device.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("params"),
                    size: size_of::<EvalParams>() as u64,
                    usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                }),
                inputs: Default::default(),
                outputs: Default::default(),
                staging: None,
                packed: Default::default(),
            });
        }
        slots
    }

    /// Slots go back for the next call, unless the call failed (their buffers may still be
    /// mapped or in use).
    pub(crate) fn give_back(&self, slots: Vec<Slot>, ok: bool) {
        if ok {
            self.0
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .extend(slots);
        }
    }
}

/// The bytes a slot's buffers need for the largest of a call's chunks.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SlotSizes {
    /// The three tables.
    inputs: [u64; 3],
    /// Positions, first and second derivatives (16 bytes for an order not asked for).
    outputs: [u64; 3],
}

impl SlotSizes {
    /// For `eval` chunks at `per` samples per segment.
    pub(crate) fn for_chunks(
        chunks: &[Chunk],
        dim: usize,
        per: u32,
        derivatives: Derivatives,
    ) -> Self {
        let largest = |f: fn(&Chunk) -> usize| chunks.iter().map(f).max().unwrap_or(0) as u64;
        SlotSizes {
            inputs: [
                largest(|c| c.nodes.len()) * 4 * node_floats(dim) as u64,
                largest(|c| c.segments) * size_of::<SegmentEntry>() as u64,
                super::plan::table_bytes(per),
            ],
            outputs: outputs(largest(|c| c.samples.len()), dim, derivatives),
        }
    }

    /// For `at` chunks.
    pub(crate) fn for_at(chunks: &[AtChunk], dim: usize, derivatives: Derivatives) -> Self {
        let largest = |f: fn(&AtChunk) -> usize| chunks.iter().map(f).max().unwrap_or(0) as u64;
        let nodes = largest(|c| c.nodes.len());
        SlotSizes {
            inputs: [
                nodes * 4 * node_floats(dim) as u64,
                nodes * size_of::<Knot>() as u64,
                largest(|c| query_entries(c.samples.len(), c.runs)) * size_of::<Query>() as u64,
            ],
            outputs: outputs(largest(|c| c.samples.len()), dim, derivatives),
        }
    }
}

/// Output bytes for `samples` samples: positions and the orders asked for, 16 bytes else.
fn outputs(samples: u64, dim: usize, derivatives: Derivatives) -> [u64; 3] {
    let bytes = samples * 4 * dim as u64;
    std::array::from_fn(|i| {
        if i <= derivatives.order() as usize {
            bytes
        } else {
            16
        }
    })
}

/// Sizes a slot's buffers (`sizes`) for `transfer` and binds them by the kernels' bind
/// group `layout`.
pub(crate) fn prepare(
    device: &Device,
    layout: &wgpu::BindGroupLayout,
    transfer: Transfer,
    slot: &mut Slot,
    sizes: SlotSizes,
) -> wgpu::BindGroup {
    use wgpu::BufferUsages as U;
    let mapped = transfer == Transfer::Mapped;
    let read = U::STORAGE | if mapped { U::MAP_WRITE } else { U::COPY_DST };
    // COPY_SRC on both paths: device-resident results are copied out on the device.
    let out = U::STORAGE | U::COPY_SRC | if mapped { U::MAP_READ } else { U::empty() };
    let d = &device.device;
    for ((buffer, bytes), name) in slot
        .inputs
        .iter_mut()
        .zip(sizes.inputs)
        .zip(["table 1", "table 2", "table 3"])
    {
        buffer.at_least(d, bytes, read, name);
    }
    const NAMES: [&str; 3] = ["points", "derivatives", "second derivatives"];
    for ((buffer, bytes), name) in slot.outputs.iter_mut().zip(sizes.outputs).zip(NAMES) {
        buffer.at_least(d, bytes, out, name);
    }
    if mapped {
        slot.staging = None;
    } else {
        let copies = slot.staging.get_or_insert_with(Default::default);
        for ((buffer, bytes), name) in copies.iter_mut().zip(sizes.outputs).zip(NAMES) {
            buffer.at_least(d, bytes, U::MAP_READ | U::COPY_DST, name);
        }
    }
    let [a, b, c] = &slot.inputs;
    let [points, first, second] = &slot.outputs;
    let entries = [
        bind(0, &slot.params),
        bind(1, a.get()),
        bind(2, b.get()),
        bind(3, c.get()),
        bind(4, points.get()),
        bind(5, first.get()),
        bind(6, second.get()),
    ];
    d.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("eval"),
        layout,
        entries: &entries,
    })
}

/// Packs an `eval` chunk's tables into the slot's host vectors: nodes, segments, and the
/// basis table for S samples per segment.
pub(crate) fn pack_eval(slot: &mut Slot, curves: &Curves, chunk: &Chunk, table: &[[f32; 12]]) {
    let [nodes, segments, bases] = &mut slot.packed;
    nodes.resize(chunk.nodes.len() * node_floats(curves.dim()), 0);
    segments.resize(chunk.segments * 2, 0);
    pack(
        curves,
        chunk,
        bytemuck::cast_slice_mut(nodes),
        bytemuck::cast_slice_mut(segments),
    );
    bases.clear();
    bases.extend_from_slice(bytemuck::cast_slice(table));
}

/// Packs an `at` chunk's tables into the slot's host vectors: nodes, knots and queries.
pub(crate) fn pack_queries(
    slot: &mut Slot,
    curves: &Curves,
    parameters: &Parameters,
    extrapolate: Extrapolate,
    chunk: &AtChunk,
) {
    let [nodes, knots, queries] = &mut slot.packed;
    nodes.resize(chunk.nodes.len() * node_floats(curves.dim()), 0);
    knots.resize(chunk.nodes.len() * 2, 0);
    queries.resize(query_entries(chunk.samples.len(), chunk.runs) * 2, 0);
    pack_at(
        curves,
        parameters,
        extrapolate,
        chunk,
        bytemuck::cast_slice_mut(nodes),
        bytemuck::cast_slice_mut(knots),
        bytemuck::cast_slice_mut(queries),
    );
}

/// Hands the slot's packed tables to its input buffers, and `params` (an [`EvalParams`] or
/// an `AtParams`) to its parameters: copied into the mapped buffers
/// ([`Transfer::Mapped`]), else through the queue (which copies twice: into its staging
/// memory, then into the buffer).
pub(crate) fn upload(
    device: &Device,
    transfer: Transfer,
    slot: &mut Slot,
    params: &[u8],
) -> Result<()> {
    device.queue.write_buffer(&slot.params, 0, params);
    // A table's data is at least 4 bytes (buffers are at least 16): pad empty ones.
    let tables: Vec<(&wgpu::Buffer, &[u8])> = slot
        .inputs
        .iter()
        .zip(&slot.packed)
        .filter(|(_, data)| !data.is_empty())
        .map(|(b, data)| (b.get(), bytemuck::cast_slice::<u32, u8>(data)))
        .collect();
    match transfer {
        Transfer::Mapped => {
            map_for_upload(device, &tables)?;
            // wgpu's mapped views are write-only (they may be write-combined memory).
            for (buffer, data) in tables {
                let mut view = buffer
                    .get_mapped_range_mut(..data.len() as u64)
                    .map_err(|e| Error::gpu_from("mapping a table", e))?;
                view.copy_from_slice(data);
                drop(view);
                buffer.unmap();
            }
        }
        Transfer::Staging => {
            for (buffer, data) in tables {
                device.queue.write_buffer(buffer, 0, data);
            }
        }
    }
    Ok(())
}

/// Maps idle buffers (their slot's last chunk was read back) for writing: the maps
/// complete on the next poll.
fn map_for_upload(device: &Device, buffers: &[(&wgpu::Buffer, &[u8])]) -> Result<()> {
    let (tx, rx) = mpsc::channel();
    for (buffer, data) in buffers {
        let tx = tx.clone();
        buffer.map_async(wgpu::MapMode::Write, ..data.len() as u64, move |r| {
            let _ = tx.send(r);
        });
    }
    let started = Instant::now();
    let mut ready = 0;
    while ready < buffers.len() {
        let _ = device.device.poll(wgpu::PollType::Poll);
        match rx.try_recv() {
            Ok(Ok(())) => ready += 1,
            Ok(Err(e)) => return Err(Error::gpu_from("mapping for upload", e)),
            Err(_) if started.elapsed() > device.wait_bound => {
                return Err(Error::gpu(format!(
                    "mapping for upload did not finish within {:?}",
                    device.wait_bound
                )));
            }
            Err(_) => std::thread::yield_now(),
        }
    }
    Ok(())
}

/// A bind group entry for a whole buffer.
/// A buffer of at least `bytes`, rounded up to 16 (and 16 for nothing), not mapped.
pub(crate) fn buffer(
    device: &wgpu::Device,
    label: &str,
    bytes: u64,
    usage: wgpu::BufferUsages,
) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: bytes.max(16).next_multiple_of(16),
        usage,
        mapped_at_creation: false,
    })
}

fn bind(binding: u32, buffer: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
    wgpu::BindGroupEntry {
        binding,
        resource: buffer.as_entire_binding(),
    }
}
