//! The kernels: `shaders/eval.wgsl` behind a prelude per dim, the bind group layout, and
//! one compute pipeline per (entry point, dim, S, derivatives), made on first use.

use std::collections::HashMap;
use std::sync::Mutex;

use super::device::Device;
use super::layout::TILE;
use crate::error::Result;
use crate::sampling::Derivatives;

/// The kernels' sources, without their prelude: sampling per segment, and at given
/// parameters.
const EVAL: &str = include_str!("../../shaders/eval.wgsl");
const AT: &str = include_str!("../../shaders/at.wgsl");
const PLACE: &str = include_str!("../../shaders/place.wgsl");

/// The kernel for points of `dim` coordinates: `shaders/eval.wgsl` after a prelude that
/// fixes what WGSL cannot choose by override constant. `Vec`, a point's type, keeps the
/// arithmetic to `dim` components without relying on the driver to drop unused ones;
/// `Element` is the output's element type, one vector store per sample (three scalar
/// stores for dim 3, whose vec3 array elements would be padded to 16 bytes); `Pair`
/// holds two points in one vector where they fit (`low`/`high` read them back), so that
/// the tiles kernel reads a staged segment in few loads;
/// `node_point`, `node_slope` and `node_step` read a node's fields out of the node table's
/// vec4s (`layout::node_fields`); `store` writes a sample and its derivatives. `TILE` (the workgroup size) comes from [`TILE`] here, so the two cannot
/// disagree.
pub fn shader(dim: usize) -> String {
    prelude(dim) + EVAL
}

/// The `at` kernel for points of `dim` coordinates: `shaders/at.wgsl` after the same
/// prelude as [`shader`].
pub fn at_shader(dim: usize) -> String {
    prelude(dim) + AT
}

/// The tolerance kernels (`count`, `place`) for points of `dim` coordinates:
/// `shaders/place.wgsl` after the same prelude, and `vdot`, a dot product that also takes
/// the scalars of dim 1.
pub fn place_shader(dim: usize) -> String {
    let dot = if dim == 1 { "a * b" } else { "dot(a, b)" };
    prelude(dim) + &format!("fn vdot(a: Vec, b: Vec) -> f32 {{ return {dot}; }}\n\n") + PLACE
}

/// `store`, what every kernel writes a sample with (`shaders/shared/store.wgsl`), the
/// prelude's last piece.
const STORE: &str = include_str!("../../shaders/shared/store.wgsl");

fn prelude(dim: usize) -> String {
    let (vec, element, elements, pick) = match dim {
        1 => ("f32", "f32", 1, "v"),
        2 => ("vec2<f32>", "vec2<f32>", 1, "v"),
        3 => ("vec3<f32>", "f32", 3, "v[c]"),
        _ => ("vec4<f32>", "vec4<f32>", 1, "v"),
    };
    // A node's point, slope and step to the next node out of its records, as
    // `node_fields` in src/gpu/layout.rs lays them out.
    let (point, slope, step) = match dim {
        1 => ("nodes[n].x", "nodes[n].z", "nodes[n].y"),
        2 => (
            "nodes[2u * n].xy",
            "nodes[2u * n].zw",
            "nodes[2u * n + 1u].xy",
        ),
        3 => (
            "nodes[3u * n].xyz",
            "nodes[3u * n + 1u].xyz",
            "nodes[3u * n + 2u].xyz",
        ),
        _ => ("nodes[3u * n]", "nodes[3u * n + 1u]", "nodes[3u * n + 2u]"),
    };
    // Two points in one vector where they fit (dim 1 and 2), else an array of two.
    let (pair, low, high) = match dim {
        1 => ("vec2<f32>", "p.x", "p.y"),
        2 => ("vec4<f32>", "p.xy", "p.zw"),
        _ => ("array<Vec, 2>", "p[0]", "p[1]"),
    };
    format!(
        "// Prelude for dim {dim}, written by shader() in src/gpu/pipelines.rs.\n\
         const DIM: u32 = {dim}u;\n\
         const TILE: u32 = {TILE}u;\n\
         alias Vec = {vec};\n\
         fn node_point(n: u32) -> Vec {{ return {point}; }}\n\
         fn node_slope(n: u32) -> Vec {{ return {slope}; }}\n\
         fn node_step(n: u32) -> Vec {{ return {step}; }}\n\
         alias Element = {element};\n\
         const ELEMENTS: u32 = {elements}u;\n\
         fn element(v: Vec, c: u32) -> Element {{ return {pick}; }}\n\
         alias Pair = {pair};\n\
         fn low(p: Pair) -> Vec {{ return {low}; }}\n\
         fn high(p: Pair) -> Vec {{ return {high}; }}\n\n{STORE}",
    )
}

/// Which kernel to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Kernel {
    /// The Hermite evaluation, S samples per segment (`shaders/eval.wgsl`).
    Eval,
    /// The same stores with no loads or arithmetic (a benchmark's ceiling).
    StoreOnly,
    /// The Hermite evaluation at given parameters (`shaders/at.wgsl`; one shape).
    At,
}

/// How the kernel's invocations map onto samples (both shapes give the same results
/// within f32 rounding).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Shape {
    /// `eval`: a workgroup stages `TILE` (64) segments, then neighbouring invocations write
    /// neighbouring samples (coalesced stores, what real GPUs want).
    Tiles,
    /// `eval_lanes`: one invocation per segment looping over its samples (fastest where
    /// the "GPU" is a CPU's SIMD lanes, as on lavapipe).
    Lanes,
}

impl Shape {
    /// The shape for an adapter: lanes on CPU adapters, tiles elsewhere.
    pub fn for_adapter(info: &wgpu::AdapterInfo) -> Self {
        if info.device_type == wgpu::DeviceType::Cpu {
            Shape::Lanes
        } else {
            Shape::Tiles
        }
    }

    /// `tiles` or `lanes`.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "tiles" => Some(Shape::Tiles),
            "lanes" => Some(Shape::Lanes),
            _ => None,
        }
    }

    fn entry_point(self, kernel: Kernel) -> &'static str {
        match (self, kernel) {
            (Shape::Tiles, Kernel::Eval) => "eval",
            (Shape::Tiles, Kernel::StoreOnly) => "store_only",
            (Shape::Lanes, Kernel::Eval) => "eval_lanes",
            (Shape::Lanes, Kernel::StoreOnly) => "store_only_lanes",
            (Shape::Tiles, Kernel::At) => "at",
            (Shape::Lanes, Kernel::At) => "at_lanes",
        }
    }
}

/// A pipeline's entry point, dim (its shader module) and override constants (S, the
/// order of derivatives).
type PipelineKey = (&'static str, usize, u32, u32);

/// The bind group layout (both kernels bind a uniform, three read-only tables and three
/// outputs), one shader module per (source, dim) and one pipeline per key.
pub(crate) struct Pipelines {
    pub(crate) layout: wgpu::BindGroupLayout,
    pipeline_layout: wgpu::PipelineLayout,
    modules: Mutex<HashMap<(&'static str, usize), wgpu::ShaderModule>>,
    pipelines: Mutex<HashMap<PipelineKey, wgpu::ComputePipeline>>,
}

impl Pipelines {
    /// The layouts every kernel shares: params (uniform), nodes, segments, the basis table
    /// (read-only storage), points and derivatives (read-write storage).
    pub(crate) fn new(device: &Device) -> Result<Self> {
        device.scoped("the bind group layout", || {
            let entry = |binding, ty| layout_entry(binding, wgpu::ShaderStages::COMPUTE, ty);
            let storage = |read_only| wgpu::BufferBindingType::Storage { read_only };
            let d = &device.device;
            let layout = d.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("eval"),
                entries: &[
                    entry(0, wgpu::BufferBindingType::Uniform),
                    entry(1, storage(true)),
                    entry(2, storage(true)),
                    entry(3, storage(true)),
                    entry(4, storage(false)),
                    entry(5, storage(false)),
                    entry(6, storage(false)),
                ],
            });
            let pipeline_layout = d.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("eval"),
                bind_group_layouts: &[Some(&layout)],
                immediate_size: 0,
            });
            Ok(Pipelines {
                layout,
                pipeline_layout,
                modules: Mutex::default(),
                pipelines: Mutex::default(),
            })
        })
    }

    /// The pipeline of `kernel` in `shape` for `dim`, S and derivatives.
    pub(crate) fn get(
        &self,
        device: &Device,
        shape: Shape,
        kernel: Kernel,
        dim: usize,
        per: u32,
        derivatives: Derivatives,
    ) -> Result<wgpu::ComputePipeline> {
        let key = (shape.entry_point(kernel), dim, per, derivatives.order());
        let all = [
            ("DERIVATIVES", f64::from(derivatives.order())),
            ("SAMPLES", f64::from(per)),
        ];
        // `at.wgsl` has no S.
        let constants = &all[..if kernel == Kernel::At { 1 } else { 2 }];
        self.cached(device, key, Some(&self.pipeline_layout), constants, || {
            if kernel == Kernel::At {
                self.module(device, "at.wgsl", dim, at_shader)
            } else {
                self.module(device, "eval.wgsl", dim, shader)
            }
        })
    }

    /// The pipeline of `key` (its entry point first) from the cache, or made from `module`
    /// with `layout` (`None`: the one its bindings imply) and `constants`, and kept.
    fn cached(
        &self,
        device: &Device,
        key: PipelineKey,
        layout: Option<&wgpu::PipelineLayout>,
        constants: &[(&str, f64)],
        module: impl FnOnce() -> wgpu::ShaderModule,
    ) -> Result<wgpu::ComputePipeline> {
        let mut cache = self.pipelines.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(p) = cache.get(&key) {
            return Ok(p.clone());
        }
        let pipeline = device.scoped("creating the pipeline", || {
            let module = module();
            Ok(device
                .device
                .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some(key.0),
                    layout,
                    module: &module,
                    entry_point: Some(key.0),
                    compilation_options: wgpu::PipelineCompilationOptions {
                        constants,
                        zero_initialize_workgroup_memory: false,
                    },
                    cache: None,
                }))
        })?;
        cache.insert(key, pipeline.clone());
        Ok(pipeline)
    }

    /// The shader module `label` for `dim`, made by `source` on first use.
    fn module(
        &self,
        device: &Device,
        label: &'static str,
        dim: usize,
        source: impl FnOnce(usize) -> String,
    ) -> wgpu::ShaderModule {
        let mut modules = self.modules.lock().unwrap_or_else(|p| p.into_inner());
        modules
            .entry((label, dim))
            .or_insert_with(|| {
                device
                    .device
                    .create_shader_module(wgpu::ShaderModuleDescriptor {
                        label: Some(label),
                        source: wgpu::ShaderSource::Wgsl(source(dim).into()),
                    })
            })
            .clone()
    }

    /// A tolerance kernel (`count`, `place`: `shaders/place.wgsl` for `dim`), with the
    /// bind group layout its entry point's bindings imply.
    pub(crate) fn placing(
        &self,
        device: &Device,
        entry: &'static str,
        dim: usize,
        derivatives: Derivatives,
    ) -> Result<wgpu::ComputePipeline> {
        let key = (entry, dim, 0, derivatives.order());
        let constants = [("DERIVATIVES", f64::from(derivatives.order()))];
        self.cached(device, key, None, &constants, || {
            self.module(device, "place.wgsl", dim, place_shader)
        })
    }
}

/// A bind group layout's entry for a buffer, uniform or storage, at `binding`, seen by
/// `visibility`: the one builder of every layout here, the renderer's and the benchmarks'.
pub fn layout_entry(
    binding: u32,
    visibility: wgpu::ShaderStages,
    ty: wgpu::BufferBindingType,
) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Buffer {
            ty,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

/// One compute pass of `workgroups` (x, y) workgroups, with no timestamps.
pub(crate) fn dispatch(
    encoder: &mut wgpu::CommandEncoder,
    pipeline: &wgpu::ComputePipeline,
    group: &wgpu::BindGroup,
    workgroups: (u32, u32),
) {
    dispatch_timed(encoder, pipeline, group, workgroups, None);
}

/// One compute pass of `workgroups` (x, y) workgroups, writing device timestamps at its
/// start and end where `timestamp_writes` asks.
pub(crate) fn dispatch_timed(
    encoder: &mut wgpu::CommandEncoder,
    pipeline: &wgpu::ComputePipeline,
    group: &wgpu::BindGroup,
    workgroups: (u32, u32),
    timestamp_writes: Option<wgpu::ComputePassTimestampWrites<'_>>,
) {
    let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
        label: None,
        timestamp_writes,
    });
    pass.set_pipeline(pipeline);
    pass.set_bind_group(0, group, &[]);
    pass.dispatch_workgroups(workgroups.0, workgroups.1, 1);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gpu::layout::{AtParams, EvalParams, LAST_SEGMENT};

    /// The kernel parses and validates with naga (no GPU needed) for every dim, its
    /// workgroups are [`TILE`] wide, and the Rust twins match its layout.
    #[test]
    fn shader_validates_and_layouts_match() {
        for dim in 1..=4 {
            let validate = |source: &str, name: &str| {
                let module = naga::front::wgsl::parse_str(source)
                    .unwrap_or_else(|e| panic!("{name} for dim {dim}: {e}"));
                naga::valid::Validator::new(
                    naga::valid::ValidationFlags::all(),
                    naga::valid::Capabilities::default(),
                )
                .validate(&module)
                .unwrap_or_else(|e| panic!("{name} for dim {dim}: {e:?}"));
                module
            };
            let place = validate(&place_shader(dim), "place.wgsl");
            for entry in ["count", "place"] {
                let e = place
                    .entry_points
                    .iter()
                    .find(|e| e.name == entry)
                    .expect(entry);
                assert_eq!(e.workgroup_size, [TILE, 1, 1], "{entry}");
            }
            let at = validate(&at_shader(dim), "at.wgsl");
            for entry in ["at", "at_lanes"] {
                let e = at
                    .entry_points
                    .iter()
                    .find(|e| e.name == entry)
                    .expect(entry);
                assert_eq!(e.workgroup_size, [TILE, 1, 1], "{entry}");
            }
            let module = validate(&shader(dim), "eval.wgsl");
            for entry in ["eval", "store_only", "eval_lanes", "store_only_lanes"] {
                let e = module
                    .entry_points
                    .iter()
                    .find(|e| e.name == entry)
                    .unwrap_or_else(|| panic!("{entry} in eval.wgsl"));
                assert_eq!(e.workgroup_size, [TILE, 1, 1], "{entry}: workgroup size");
            }
        }
        let module = naga::front::wgsl::parse_str(&shader(2)).unwrap();
        let mut layouter = naga::proc::Layouter::default();
        layouter.update(module.to_ctx()).unwrap();
        let params = module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some("Params"))
            .expect("Params in eval.wgsl");
        assert_eq!(layouter[params.0].size as usize, size_of::<EvalParams>());
        let at = naga::front::wgsl::parse_str(&at_shader(2)).unwrap();
        let mut at_layouter = naga::proc::Layouter::default();
        at_layouter.update(at.to_ctx()).unwrap();
        let at_params = at
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some("Params"))
            .expect("Params in at.wgsl");
        assert_eq!(
            at_layouter[at_params.0].size as usize,
            size_of::<AtParams>()
        );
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
    }
}
