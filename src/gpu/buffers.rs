//! The device memory of an evaluation: buffers that grow to the largest size asked of
//! them, one [`Slot`] of them per chunk in flight (pooled from call to call), and the two
//! ways data crosses to the device and back ([`Transfer`]).

use std::sync::{Mutex, mpsc};
use std::time::{Duration, Instant};

use super::device::Device;
use super::layout::{Chunk, Params, SegmentEntry, node_floats, pack};
use crate::curves::Curves;
use crate::error::{Error, Result};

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
    nodes: Buffer,
    segments: Buffer,
    pub(crate) points: Buffer,
    pub(crate) derivatives: Buffer,
    /// Readback copies, for [`Transfer::Staging`].
    pub(crate) staging: Option<(Buffer, Buffer)>,
    packed_nodes: Vec<f32>,
    packed_segments: Vec<SegmentEntry>,
}

impl Slot {
    /// The buffers results are mapped from: the staging copies, or the output itself.
    pub(crate) fn readback(&self) -> (&wgpu::Buffer, &wgpu::Buffer) {
        match &self.staging {
            Some((a, b)) => (a.get(), b.get()),
            None => (self.points.get(), self.derivatives.get()),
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

/// Bytes of the largest chunk's positions (a slot's output buffers are sized for it).
pub(crate) fn output_bytes(chunks: &[Chunk], dim: usize) -> u64 {
    chunks.iter().map(|c| c.samples.len()).max().unwrap_or(0) as u64 * 4 * dim as u64
}

/// The basis table for S samples per segment (read by the tiles kernel).
pub(crate) fn table_buffer(device: &Device, samples_per_segment: u32) -> wgpu::Buffer {
    let table = crate::basis::table(samples_per_segment);
    let buffer = device.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("bases"),
        size: super::plan::table_bytes(samples_per_segment),
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    device
        .queue
        .write_buffer(&buffer, 0, bytemuck::cast_slice(&table));
    buffer
}

/// The bytes a slot's buffers need for the largest of a call's chunks.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SlotSizes {
    nodes: u64,
    segments: u64,
    output: u64,
    derivatives: u64,
}

impl SlotSizes {
    pub(crate) fn for_chunks(chunks: &[Chunk], dim: usize, derivatives: bool) -> Self {
        let largest = |f: fn(&Chunk) -> usize| chunks.iter().map(f).max().unwrap_or(0) as u64;
        let output = output_bytes(chunks, dim);
        SlotSizes {
            nodes: largest(|c| c.nodes.len()) * 4 * node_floats(dim) as u64,
            segments: largest(|c| c.segments) * size_of::<SegmentEntry>() as u64,
            output,
            derivatives: if derivatives { output } else { 16 },
        }
    }
}

/// Sizes a slot's buffers (`sizes`) for `transfer` and binds them with `table` by the
/// kernels' bind group `layout`.
pub(crate) fn prepare(
    device: &Device,
    layout: &wgpu::BindGroupLayout,
    transfer: Transfer,
    slot: &mut Slot,
    table: &wgpu::Buffer,
    sizes: SlotSizes,
) -> wgpu::BindGroup {
    use wgpu::BufferUsages as U;
    let mapped = transfer == Transfer::Mapped;
    let read = U::STORAGE | if mapped { U::MAP_WRITE } else { U::COPY_DST };
    let out = U::STORAGE | if mapped { U::MAP_READ } else { U::COPY_SRC };
    let d = &device.device;
    slot.nodes.at_least(d, sizes.nodes, read, "nodes");
    slot.segments.at_least(d, sizes.segments, read, "segments");
    slot.points.at_least(d, sizes.output, out, "points");
    slot.derivatives
        .at_least(d, sizes.derivatives, out, "derivatives");
    if mapped {
        slot.staging = None;
    } else {
        let (a, b) = slot.staging.get_or_insert_with(Default::default);
        let staging = U::MAP_READ | U::COPY_DST;
        a.at_least(d, sizes.output, staging, "points readback");
        b.at_least(d, sizes.derivatives, staging, "derivatives readback");
    }
    let entries = [
        bind(0, &slot.params),
        bind(1, slot.nodes.get()),
        bind(2, slot.segments.get()),
        bind(3, table),
        bind(4, slot.points.get()),
        bind(5, slot.derivatives.get()),
    ];
    d.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("eval"),
        layout,
        entries: &entries,
    })
}

/// Time spent handing a chunk's tables over: packing them, then copying them in.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct UploadTime {
    pub(crate) pack: Duration,
    pub(crate) copy: Duration,
}

/// Packs a chunk's control data into the slot's vectors and hands it to its node and
/// segment tables: copied into the mapped buffers ([`Transfer::Mapped`]), else through the
/// queue (which copies twice: into its staging memory, then into the buffer).
pub(crate) fn upload(
    device: &Device,
    transfer: Transfer,
    slot: &mut Slot,
    curves: &Curves,
    chunk: &Chunk,
) -> Result<UploadTime> {
    let params = Params {
        segments: chunk.segments as u32,
        _pad: [0; 3],
    };
    device
        .queue
        .write_buffer(&slot.params, 0, bytemuck::bytes_of(&params));
    let node_len = chunk.nodes.len() * node_floats(curves.dim());
    let t = Instant::now();
    slot.packed_nodes.resize(node_len, 0.0);
    slot.packed_segments.resize(chunk.segments, [0; 2]);
    pack(
        curves,
        chunk,
        &mut slot.packed_nodes,
        &mut slot.packed_segments,
    );
    let pack_time = t.elapsed();
    let t = Instant::now();
    let tables: [(&wgpu::Buffer, &[u8]); 2] = [
        (slot.nodes.get(), bytemuck::cast_slice(&slot.packed_nodes)),
        (
            slot.segments.get(),
            bytemuck::cast_slice(&slot.packed_segments),
        ),
    ];
    match transfer {
        Transfer::Mapped => {
            map_for_upload(device, tables.map(|(b, d)| (b, d.len() as u64)))?;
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
    Ok(UploadTime {
        pack: pack_time,
        copy: t.elapsed(),
    })
}

/// Maps idle buffers (their slot's last chunk was read back) for writing: the maps
/// complete on the next poll.
fn map_for_upload(device: &Device, buffers: [(&wgpu::Buffer, u64); 2]) -> Result<()> {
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
fn bind(binding: u32, buffer: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
    wgpu::BindGroupEntry {
        binding,
        resource: buffer.as_entire_binding(),
    }
}
