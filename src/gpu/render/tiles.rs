//! Strokes by a compute rasteriser (`shaders/raster.wgsl`, then `shaders/resolve.wgsl`):
//! the pieces binned into tiles in order, each pixel composited front to back until it is
//! opaque, which is faster where strokes cover the picture many times over.

use wgpu::util::DeviceExt;

use super::draw::Draw;
use super::spans::Spans;
use super::view::{PALETTE, ViewStyle};
use crate::error::{Error, Result};
use crate::gpu::DEFAULT_WAIT_BOUND;
use crate::gpu::buffers::buffer;
use crate::gpu::device;
use crate::gpu::pipelines::{dispatch, layout_entry};
use crate::gpu::scan::{SCAN_BLOCK, Scan, ScanBuffers};

/// The tile rasteriser's passes: `bin_count`, `tile_starts`, `bin_scatter`, `raster`.
const RASTER: &str = include_str!("../../../shaders/raster.wgsl");

/// The pass that puts the composited pixels on the target: `vs_cover`, `fs_resolve`.
const RESOLVE: &str = include_str!("../../../shaders/resolve.wgsl");

/// The side of a bin tile, in pixels (`TILE` in the shader).
const TILE_PX: u32 = 64;

/// The most pieces one chunk holds: a list entry keeps a piece's index in 23 bits, and
/// the blocks of its tile it meets above them (`INDEX_BITS` in shaders/raster.wgsl).
const MOST_PIECES: u64 = 1 << 23;

/// Most list entries one `raster` dispatch walks per pixel: 224 batches of 256, about
/// 62 500 loop iterations, within llvmpipe's 65 535.
const SLICE: u32 = 57_344;

/// Loop iterations one invocation of the bin passes may take: llvmpipe ends an
/// invocation's loops after 65 535, and real GPUs have watchdogs.
const BIN_WORK: u32 = 60_000;

/// Pieces per invocation of the bin passes unless a block runs past its budget: about
/// 4 iterations a piece on the render benchmark's pictures (`hermite bench --render`), a
/// sixth of `BIN_WORK`.
const BLOCK: u64 = 4096;

/// Twin of `Params` in `shaders/raster.wgsl`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, bytemuck::Pod, bytemuck::Zeroable)]
struct RasterParams {
    look: ViewStyle,
    dim: u32,
    points_base: u32,
    spans_base: u32,
    first: u32,
    pieces: u32,
    block: u32,
    blocks: u32,
    tiles_x: u32,
    tiles_y: u32,
    band: u32,
    width: u32,
    rows: u32,
    slice: u32,
    slice_len: u32,
    budget: u32,
    pad: u32,
}

const _: () = assert!(size_of::<RasterParams>() == 112);

/// Twin of `Band` in `shaders/resolve.wgsl`: the rows of the target a band covers.
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Band {
    width: u32,
    first: u32,
    rows: u32,
    pad: u32,
}

/// What every band and chunk of one [`Tiles::draw`] shares.
struct Setup<'a> {
    device: &'a wgpu::Device,
    queue: &'a wgpu::Queue,
    points: &'a wgpu::Buffer,
    spans: &'a Spans,
    /// The largest storage binding, and the alignment of a binding's offset.
    binding: u64,
    align: u64,
    /// f32 per sample in `points`, u32 per sample in the spans.
    floats: u64,
    words: u64,
    /// The parameters common to every pass.
    base: RasterParams,
}

/// Strokes by a compute rasteriser (`shaders/raster.wgsl`), reading the samples from
/// storage: the pieces binned into 64-pixel tiles in order (a count, a prefix sum, a
/// scatter), each pixel composited front to back from its tile's list until it is opaque,
/// then one render pass blending the result onto the target. Large batches go in chunks of
/// pieces, the last first; tall pictures in bands of rows.
#[derive(Debug)]
pub(super) struct Tiles {
    bin_count: wgpu::ComputePipeline,
    bin_scatter: wgpu::ComputePipeline,
    tile_starts: wgpu::ComputePipeline,
    raster: wgpu::ComputePipeline,
    tile_flags: wgpu::ComputePipeline,
    scan: Scan,
    resolve: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    resolve_layout: wgpu::BindGroupLayout,
}

/// The least a binding holds past the device's storage offset alignment: 64 composited
/// pixels of 16 bytes.
const MIN_BINDING: u64 = 64 * 16;

/// Refuses a cap on the tile rasteriser's bindings (`RendererOptions::with_max_binding`)
/// below [`MIN_BINDING`] past `device`'s storage offset alignment.
pub(super) fn check_binding(device: &wgpu::Device, bytes: u64) -> Result<()> {
    let least = u64::from(device.limits().min_storage_buffer_offset_alignment) + MIN_BINDING;
    if bytes / 16 * 16 < least {
        return Err(Error::Invalid(format!(
            "a tile binding cap of {bytes} bytes: this device needs at least {least}"
        )));
    }
    Ok(())
}

impl Tiles {
    pub(super) fn new(device: &wgpu::Device, format: wgpu::TextureFormat) -> Self {
        use wgpu::BufferBindingType as B;
        use wgpu::ShaderStages as S;
        let module = |label, source: &str| {
            device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(label),
                source: wgpu::ShaderSource::Wgsl(source.into()),
            })
        };
        let (strokes, resolve) = (
            module("raster.wgsl", &format!("{PALETTE}\n{RASTER}")),
            module("resolve.wgsl", RESOLVE),
        );
        let storage = |read_only| B::Storage { read_only };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("strokes"),
            entries: &[
                layout_entry(0, S::COMPUTE, B::Uniform),
                layout_entry(1, S::COMPUTE, storage(true)),
                layout_entry(2, S::COMPUTE, storage(true)),
                layout_entry(3, S::COMPUTE, storage(false)),
                layout_entry(4, S::COMPUTE, storage(false)),
                layout_entry(5, S::COMPUTE, storage(false)),
                layout_entry(6, S::COMPUTE, storage(false)),
                layout_entry(7, S::COMPUTE, storage(false)),
                layout_entry(8, S::COMPUTE, storage(false)),
            ],
        });
        let resolve_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("resolve"),
            entries: &[
                layout_entry(0, S::FRAGMENT, B::Uniform),
                layout_entry(1, S::FRAGMENT, storage(true)),
            ],
        });
        let pipeline_layout = |layout: &wgpu::BindGroupLayout| {
            device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: None,
                bind_group_layouts: &[Some(layout)],
                immediate_size: 0,
            })
        };
        let compute = pipeline_layout(&layout);
        let make = |entry: &str| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(entry),
                layout: Some(&compute),
                module: &strokes,
                entry_point: Some(entry),
                // Every workgroup variable is written before it is read.
                compilation_options: wgpu::PipelineCompilationOptions {
                    zero_initialize_workgroup_memory: false,
                    ..Default::default()
                },
                cache: None,
            })
        };
        let resolve = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("resolve.wgsl"),
            layout: Some(&pipeline_layout(&resolve_layout)),
            vertex: wgpu::VertexState {
                module: &resolve,
                entry_point: Some("vs_cover"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: None,
            multisample: wgpu::MultisampleState::default(),
            fragment: Some(wgpu::FragmentState {
                module: &resolve,
                entry_point: Some("fs_resolve"),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format,
                    blend: Some(wgpu::BlendState::PREMULTIPLIED_ALPHA_BLENDING),
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        });
        Tiles {
            bin_count: make("bin_count"),
            bin_scatter: make("bin_scatter"),
            tile_starts: make("tile_starts"),
            raster: make("raster"),
            tile_flags: make("tile_flags"),
            scan: Scan::new(device),
            resolve,
            layout,
            resolve_layout,
        }
    }

    /// Submits the binning and compositing on `draw.queue` and records the pass that puts
    /// the strokes on the target into `encoder` (see [`super::Renderer::draw`]), every
    /// binding capped at `max_binding` bytes where given.
    pub(super) fn draw(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        draw: &Draw<'_>,
        max_binding: Option<u64>,
    ) -> Result<()> {
        let &Draw {
            device,
            queue,
            points,
            spans,
            view,
            style,
            ..
        } = draw;
        use wgpu::BufferUsages as U;
        let n = spans.samples as u64;
        let floats = spans.dim as u64;
        let words = if spans.dim == 1 { 2 } else { 1 };
        if n > 1 && !points.usage().contains(U::STORAGE) {
            return Err(Error::Invalid(
                "the points buffer needs STORAGE usage: the renderer reads it in compute passes"
                    .into(),
            ));
        }
        let limits = device.limits();
        let binding = limits
            .max_storage_buffer_binding_size
            .min(limits.max_buffer_size)
            .min(u64::from(u32::MAX))
            .min(max_binding.unwrap_or(u64::MAX))
            / 16
            * 16;
        let align = u64::from(limits.min_storage_buffer_offset_alignment);
        let [width, height] = view.size;
        // Bands of rows whose composited pixels (16 bytes each) fit one binding.
        let mut band_rows = (binding / (16 * u64::from(width))).min(u64::from(height)) as u32;
        if band_rows > TILE_PX {
            band_rows -= band_rows % TILE_PX;
        }
        if band_rows == 0 || binding < align + MIN_BINDING {
            return Err(Error::Invalid(format!(
                "a picture {width} pixels wide does not fit this device's {binding}-byte bindings"
            )));
        }
        let setup = Setup {
            device,
            queue,
            points,
            spans,
            binding,
            align,
            floats,
            words,
            base: RasterParams {
                look: ViewStyle::of(view, style),
                dim: spans.dim as u32,
                width,
                ..RasterParams::default()
            },
        };
        let mut load = draw.load();
        for band in (0..height).step_by(band_rows as usize) {
            let rows = band_rows.min(height - band);
            let accum = self.band(&setup, band, rows)?;
            // Put the band on the target.
            let uniform = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("band"),
                contents: bytemuck::bytes_of(&Band {
                    width,
                    first: band,
                    rows,
                    pad: 0,
                }),
                usage: U::UNIFORM,
            });
            let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("resolve"),
                layout: &self.resolve_layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: uniform.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: accum.as_entire_binding(),
                    },
                ],
            });
            let mut pass = draw.pass(encoder, "strokes onto the target", load);
            pass.set_pipeline(&self.resolve);
            pass.set_bind_group(0, &group, &[]);
            pass.draw(0..3, 0..1);
            load = wgpu::LoadOp::Load;
        }
        Ok(())
    }

    /// Composites the band of `rows` rows from `band` down: chunk by chunk from the
    /// batch's last piece, each counted, scanned, read back (the tiles' starts, to size
    /// the lists), scattered and composited. Returns the band's composited pixels.
    fn band(&self, f: &Setup<'_>, band: u32, rows: u32) -> Result<wgpu::Buffer> {
        use wgpu::BufferUsages as U;
        let device = f.device;
        let width = f.base.width;
        let tiles_x = width.div_ceil(TILE_PX);
        let tiles_y = rows.div_ceil(TILE_PX);
        let tiles = u64::from(tiles_x * tiles_y);
        let entries = f.binding / 4;
        // A piece's iterations in `walk` at most: itself, its rows of tiles, and the tiles,
        // at most a band of the stroke's width along the rows and columns it crosses.
        let wide = (2.0 * (f.base.look.radius + 0.515) / TILE_PX as f32).ceil() as u64 + 3;
        let worst = (1 + u64::from(tiles_y) + u64::from(tiles_x + tiles_y) * wide)
            .min(1 + u64::from(tiles_y) + tiles);
        let budget = u64::from(BIN_WORK).saturating_sub(worst);
        let safe = (budget / worst).max(1);
        let mut block = BLOCK.max(safe);
        // Blocks a chunk may hold: their counts within a binding and a scan's 65 535
        // workgroups, their entries within u32 (a block's walk bins at most 4 a step).
        let most_blocks = ((entries - 1) / tiles)
            .min((65_535 * SCAN_BLOCK as u64 - 1) / tiles)
            .min(u64::from(u32::MAX) / (4 * u64::from(BIN_WORK)));
        if most_blocks == 0 || budget == 0 {
            return Err(Error::Invalid(format!(
                "a picture of {tiles} tiles does not fit this device's {}-byte bindings",
                f.binding
            )));
        }
        // Pieces a chunk may hold: its blocks' counts, its samples and its pieces must
        // each fit one binding.
        let by_samples = |per: u64| (f.binding - f.align) / (4 * per) - 1;
        let most = by_samples(f.floats)
            .min(by_samples(f.words))
            .min(f.binding / 16)
            .min(MOST_PIECES)
            .min(f.spans.samples.saturating_sub(1) as u64);
        let mut take = most.min(most_blocks * block);
        let accum = buffer(
            device,
            "composited pixels",
            u64::from(width) * u64::from(rows) * 16,
            U::STORAGE | U::COPY_DST,
        );
        let pieces = buffer(device, "pieces", take * 16, U::STORAGE);
        let owners = buffer(device, "owners", take * 4, U::STORAGE);
        // The tiles' starts, the total and the flag; the tiles' and blocks' opacity.
        let blocks = u64::from(width.div_ceil(16) * rows.div_ceil(16));
        let state = buffer(
            device,
            "tile state",
            (2 * tiles + 2 + blocks) * 4,
            U::STORAGE | U::COPY_SRC | U::COPY_DST,
        );
        let readback = buffer(
            device,
            "tile starts readback",
            (tiles + 2) * 4,
            U::MAP_READ | U::COPY_DST,
        );
        let mut counts = buffer(device, "tile counts", 16, U::STORAGE | U::COPY_DST);
        let mut scan = ScanBuffers::new(device, 1);
        let mut lists = buffer(device, "tile lists", 16, U::STORAGE);
        let mut encoder = device.create_command_encoder(&Default::default());
        encoder.clear_buffer(&accum, 0, None);
        encoder.clear_buffer(&state, 0, None);
        f.queue.submit([encoder.finish()]);
        let mut end = f.spans.samples.saturating_sub(1) as u64;
        // The front chunk (the batch's last pieces) a quarter of the others: it makes most
        // tiles opaque, and a short list walks in one slice; the chunks behind it are then
        // mostly passed over.
        let mut front = true;
        let mut front_take = (take / 4).max(1);
        while end > 0 {
            let p = if front {
                front_take.min(take).min(end)
            } else {
                take.min(end)
            };
            let first = end - p;
            let blocks = p.div_ceil(block);
            let cells = blocks * tiles + 1;
            if counts.size() < cells * 4 {
                counts = buffer(device, "tile counts", cells * 4, U::STORAGE | U::COPY_DST);
            }
            if scan.capacity() < cells as usize {
                scan = ScanBuffers::new(device, cells as usize);
            }
            // The chunk's samples, first..=end, in the bindings.
            let range = |per: u64| {
                let offset = first * per * 4 / f.align * f.align;
                (offset, (end + 1) * per * 4 - offset)
            };
            let (points_at, points_bytes) = range(f.floats);
            let (spans_at, spans_bytes) = range(f.words);
            let params = RasterParams {
                points_base: (points_at / 4) as u32,
                spans_base: (spans_at / 4) as u32,
                first: first as u32,
                pieces: p as u32,
                block: block as u32,
                blocks: blocks as u32,
                tiles_x,
                tiles_y,
                band,
                rows,
                budget: budget as u32,
                ..f.base
            };
            let group = |params: &RasterParams, counts: &wgpu::Buffer, lists: &wgpu::Buffer| {
                let uniform = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("strokes params"),
                    contents: bytemuck::bytes_of(params),
                    usage: U::UNIFORM,
                });
                let part = |buffer, offset, size| {
                    wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                        buffer,
                        offset,
                        size: std::num::NonZeroU64::new(size),
                    })
                };
                let resources = [
                    uniform.as_entire_binding(),
                    part(f.points, points_at, points_bytes),
                    part(&f.spans.spans, spans_at, spans_bytes),
                    counts.as_entire_binding(),
                    lists.as_entire_binding(),
                    accum.as_entire_binding(),
                    state.as_entire_binding(),
                    pieces.as_entire_binding(),
                    owners.as_entire_binding(),
                ];
                let entries: Vec<_> = resources
                    .into_iter()
                    .enumerate()
                    .map(|(i, resource)| wgpu::BindGroupEntry {
                        binding: i as u32,
                        resource,
                    })
                    .collect();
                device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("strokes"),
                    layout: &self.layout,
                    entries: &entries,
                })
            };
            // Count, scan, and bring each tile's start back, with the overflow flag.
            let bins = group(&params, &counts, &lists);
            let mut encoder = device.create_command_encoder(&Default::default());
            encoder.clear_buffer(&counts, 0, Some(cells * 4));
            encoder.clear_buffer(&state, 0, Some((tiles + 2) * 4));
            let workgroups = (blocks.div_ceil(64) as u32, 1);
            dispatch(&mut encoder, &self.bin_count, &bins, workgroups);
            self.scan.record(
                device,
                f.queue,
                &mut encoder,
                &counts,
                &scan,
                cells as usize,
            );
            dispatch(
                &mut encoder,
                &self.tile_starts,
                &bins,
                ((tiles + 1).div_ceil(64) as u32, 1),
            );
            encoder.copy_buffer_to_buffer(&state, 0, &readback, 0, (tiles + 2) * 4);
            f.queue.submit([encoder.finish()]);
            let bytes = (tiles + 2) * 4;
            let starts_back = device::read(
                device,
                DEFAULT_WAIT_BOUND,
                &readback,
                bytes,
                "the tile lists' sizes",
                |b| bytemuck::cast_slice::<u8, u32>(b).to_vec(),
            )?;
            if starts_back[tiles as usize + 1] != 0 {
                if block == safe {
                    return Err(Error::gpu(format!(
                        "binding strokes into tiles: a block of {block} pieces ran past its \
                         loop budget of {budget} iterations"
                    )));
                }
                // A block ran past its budget: count again in blocks sized for the worst.
                block = safe;
                take = take.min(most_blocks * block);
                continue;
            }
            let total = u64::from(starts_back[tiles as usize]);
            if total > entries && p > 1 {
                // Too many entries for one binding: half the pieces, again.
                if front {
                    front_take = p / 2;
                } else {
                    take = p / 2;
                }
                continue;
            }
            if total == 0 {
                // Every piece fell on opaque tiles: nothing to scatter or composite.
                end = first;
                front = false;
                continue;
            }
            if lists.size() < total * 4 {
                lists = buffer(device, "tile lists", total * 4, U::STORAGE);
            }
            let longest = starts_back[..=tiles as usize]
                .windows(2)
                .map(|w| w[1] - w[0])
                .max()
                .unwrap_or(0);
            // Scatter, then composite slice by slice from each list's end.
            let slice = SLICE.min((entries / 64) as u32).max(1);
            let params = RasterParams {
                slice_len: slice,
                ..params
            };
            let mut encoder = device.create_command_encoder(&Default::default());
            dispatch(
                &mut encoder,
                &self.bin_scatter,
                &group(&params, &counts, &lists),
                workgroups,
            );
            for s in 0..longest.div_ceil(slice) {
                let params = RasterParams { slice: s, ..params };
                let raster = group(&params, &counts, &lists);
                dispatch(
                    &mut encoder,
                    &self.raster,
                    &raster,
                    (width.div_ceil(16), rows.div_ceil(16)),
                );
            }
            let flags = (tiles.div_ceil(64) as u32, 1);
            dispatch(&mut encoder, &self.tile_flags, &bins, flags);
            f.queue.submit([encoder.finish()]);
            end = first;
            front = false;
        }
        Ok(accum)
    }
}
