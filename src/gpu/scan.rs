//! The exclusive prefix sum on the device (`shaders/shared/scan.wgsl`), level upon level:
//! what turns the tolerance's per-segment counts into each segment's first sample
//! (`place.rs`) and the tile rasteriser's per-tile counts into each tile's list start
//! (`render/tiles.rs`). One module, one recording function, for both.

use super::buffers::buffer;
use super::pipelines::dispatch;

/// The prefix sum's kernels (`scan_blocks`, `add_blocks`), the same for every dim.
const SOURCE: &str = include_str!("../../shaders/shared/scan.wgsl");

/// Values one workgroup of `scan_blocks` scans (twin of `SCAN_BLOCK` in the shader).
pub(crate) const SCAN_BLOCK: usize = 1024;

/// Twin of `ScanParams` in the shader: how many values a level holds.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct ScanParams {
    n: u32,
    pad: [u32; 3],
}

const _: () = assert!(size_of::<ScanParams>() == 16);

/// Sizes of each level of the prefix sum over `n` values: `n`, then its block sums, and
/// so on up to a level of one block.
pub(crate) fn levels(n: usize) -> Vec<usize> {
    let mut levels = vec![n];
    while *levels.last().expect("non-empty") > SCAN_BLOCK {
        levels.push(levels.last().expect("non-empty").div_ceil(SCAN_BLOCK));
    }
    levels
}

/// The two pipelines of the prefix sum, made from one module, with the bind group layouts
/// their bindings imply.
#[derive(Debug)]
pub(crate) struct Scan {
    blocks: wgpu::ComputePipeline,
    add: wgpu::ComputePipeline,
}

/// Per level of a prefix sum over at most `capacity` values: its parameters and the sums
/// of its blocks (the values of the level above; the top level's one sum).
#[derive(Debug)]
pub(crate) struct ScanBuffers {
    levels: Vec<(wgpu::Buffer, wgpu::Buffer)>,
    capacity: usize,
}

impl ScanBuffers {
    /// Room for a prefix sum over up to `capacity` values.
    pub(crate) fn new(device: &wgpu::Device, capacity: usize) -> Self {
        use wgpu::BufferUsages as U;
        let levels = levels(capacity)
            .iter()
            .map(|&len| {
                let sums = len.div_ceil(SCAN_BLOCK) as u64 * 4;
                (
                    buffer(device, "scan params", 16, U::UNIFORM | U::COPY_DST),
                    buffer(device, "block sums", sums, U::STORAGE),
                )
            })
            .collect();
        ScanBuffers { levels, capacity }
    }

    /// The most values a prefix sum in these buffers may take.
    pub(crate) fn capacity(&self) -> usize {
        self.capacity
    }
}

impl Scan {
    /// Compiles the shader and makes both pipelines on `device`.
    pub(crate) fn new(device: &wgpu::Device) -> Self {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("scan.wgsl"),
            source: wgpu::ShaderSource::Wgsl(SOURCE.into()),
        });
        let make = |entry: &str| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(entry),
                layout: None,
                module: &module,
                entry_point: Some(entry),
                // Every workgroup variable is written before it is read.
                compilation_options: wgpu::PipelineCompilationOptions {
                    zero_initialize_workgroup_memory: false,
                    ..Default::default()
                },
                cache: None,
            })
        };
        Scan {
            blocks: make("scan_blocks"),
            add: make("add_blocks"),
        }
    }

    /// Records into `encoder` the exclusive prefix sum of the first `n` values of `data`
    /// (at most `buffers`' capacity), in place: each level's blocks scanned with their
    /// sums written to the level above, up to one block, then each level's scanned sums
    /// added back from the top down. The levels' parameters are written through `queue`,
    /// so they are in place when `encoder` is submitted.
    pub(crate) fn record(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        data: &wgpu::Buffer,
        buffers: &ScanBuffers,
        n: usize,
    ) {
        assert!(n <= buffers.capacity, "a prefix sum past its buffers");
        let levels = levels(n);
        let groups: Vec<_> = levels
            .iter()
            .enumerate()
            .map(|(i, &len)| {
                let (params, sums) = &buffers.levels[i];
                let values = if i == 0 {
                    data
                } else {
                    &buffers.levels[i - 1].1
                };
                let p = ScanParams {
                    n: len as u32,
                    pad: [0; 3],
                };
                queue.write_buffer(params, 0, bytemuck::bytes_of(&p));
                let group = |pipeline: &wgpu::ComputePipeline| {
                    let entries: Vec<_> = [params, values, sums]
                        .into_iter()
                        .enumerate()
                        .map(|(b, buffer)| wgpu::BindGroupEntry {
                            binding: b as u32,
                            resource: buffer.as_entire_binding(),
                        })
                        .collect();
                    device.create_bind_group(&wgpu::BindGroupDescriptor {
                        label: Some("scan"),
                        layout: &pipeline.get_bind_group_layout(0),
                        entries: &entries,
                    })
                };
                let workgroups = len.div_ceil(SCAN_BLOCK) as u32;
                (group(&self.blocks), group(&self.add), workgroups)
            })
            .collect();
        for (group, _, workgroups) in &groups {
            dispatch(encoder, &self.blocks, group, (*workgroups, 1));
        }
        for (_, group, workgroups) in groups.iter().rev().skip(1) {
            dispatch(encoder, &self.add, group, (*workgroups, 1));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shader validates with naga, and its block size and parameters are the twins'.
    #[test]
    fn shader_validates_and_twins_match() {
        let module = naga::front::wgsl::parse_str(SOURCE).expect("scan.wgsl parses");
        naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::default(),
        )
        .validate(&module)
        .expect("scan.wgsl validates");
        let mut layouter = naga::proc::Layouter::default();
        layouter.update(module.to_ctx()).unwrap();
        let (params, _) = module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some("ScanParams"))
            .expect("ScanParams in scan.wgsl");
        assert_eq!(layouter[params].size as usize, size_of::<ScanParams>());
        let (_, block) = module
            .constants
            .iter()
            .find(|(_, c)| c.name.as_deref() == Some("SCAN_BLOCK"))
            .expect("SCAN_BLOCK in scan.wgsl");
        assert!(matches!(
            module.global_expressions[block.init],
            naga::Expression::Literal(naga::Literal::U32(v)) if v as usize == SCAN_BLOCK
        ));
    }

    #[test]
    fn levels_reach_one_block() {
        assert_eq!(levels(1), [1]);
        assert_eq!(levels(1024), [1024]);
        assert_eq!(levels(1025), [1025, 2]);
        assert_eq!(levels(4_194_305), [4_194_305, 4097, 5]);
    }
}
