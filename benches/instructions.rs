//! A driver for counting the kernels' instructions per sample under valgrind (no hardware
//! counters needed), and for timing them natively side by side.
//!
//! `instructions ENTRY S [SPLINES [REPS [DIM]]]` packs one batch of SPLINES uniform
//! splines of 16 points, uploads it once, and dispatches entry point ENTRY of
//! `shaders/eval.wgsl` (eval, eval_lanes, store_only, store_only_lanes; positions only)
//! once to warm up, then REPS times over the whole batch and REPS times over its first
//! half, each dispatch submitted and waited for on its own as `Gpu::time_kernel` does.
//! Nothing is packed or copied between the phases, so under
//! `valgrind --tool=callgrind --dump-after='*instructions_mark*'` each dump holds one
//! phase, and (whole − half) / (REPS · (samples − half's samples)) is what a sample costs
//! with every fixed cost of a dispatch cancelled. `scripts/instructions.sh` runs it so.
//! Natively it prints each phase's median wall time.

use std::time::{Duration, Instant};

use hermite::gpu::{Gpu, GpuOptions};
use hermite::testing::gpu::{
    Chunk, EvalParams, SegmentEntry, TILE, layout_entry, node_floats, pack, shader,
};

use hermite::testing::random;

const POINTS: usize = 16;

/// Where callgrind cuts its dumps (`--dump-after`); `label` names the phase that ends.
#[inline(never)]
fn instructions_mark(label: &str) {
    std::hint::black_box(label);
}

fn main() {
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a != "--bench")
        .collect();
    let usage = "instructions ENTRY S [SPLINES [REPS [DIM]]]";
    let entry = args.first().expect(usage).clone();
    let number =
        |i: usize, default: usize| args.get(i).map_or(default, |a| a.parse().expect(usage));
    let (per, splines, reps, dim) = (number(1, 32), number(2, 2048), number(3, 2), number(4, 2));
    assert!(
        splines >= 2 && splines % 2 == 0,
        "an even number of splines"
    );
    let gpu = match GpuOptions::from_env().and_then(|o| Gpu::with_options(&o)) {
        Ok(gpu) => gpu,
        Err(e) => return eprintln!("SKIPPED: no GPU ({e})"),
    };
    eprintln!("{}", gpu.describe());
    let curves = hermite::solve(random::uniform(dim, splines, POINTS, 1));
    let segments = splines * (POINTS - 1);
    let samples = |splines: usize| splines * ((POINTS - 1) * per + 1);
    let chunk = Chunk {
        start: (0, 0),
        nodes: 0..splines * POINTS,
        samples: 0..samples(splines),
        segments,
    };
    let mut nodes = vec![0f32; chunk.nodes.len() * node_floats(dim)];
    let mut entries: Vec<SegmentEntry> = vec![[0; 2]; segments];
    pack(&curves, &chunk, &mut nodes, &mut entries);
    let table: Vec<f32> = hermite::basis::table(per as u32).concat();

    let (device, queue) = (gpu.device(), gpu.queue());
    let storage = wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST;
    let buffer = |bytes: &[u8], usage| {
        let b = device.create_buffer(&wgpu::BufferDescriptor {
            label: None,
            size: (bytes.len() as u64).max(16).next_multiple_of(16),
            usage,
            mapped_at_creation: false,
        });
        queue.write_buffer(&b, 0, bytes);
        b
    };
    let params = |segments: usize| {
        buffer(
            bytemuck::bytes_of(&EvalParams {
                segments: segments as u32,
                pad: [0; 3],
            }),
            wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        )
    };
    let (whole, half) = (params(segments), params(segments / 2));
    let nodes = buffer(bytemuck::cast_slice(&nodes), storage);
    let entries = buffer(bytemuck::cast_slice(&entries), storage);
    let table = buffer(bytemuck::cast_slice(&table), storage);
    let points = buffer(&vec![0; samples(splines) * dim * 4], storage);
    let unused = buffer(&[0; 16], storage);

    let layout_entry = |binding, ty| layout_entry(binding, wgpu::ShaderStages::COMPUTE, ty);
    let read = |read_only| wgpu::BufferBindingType::Storage { read_only };
    let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: None,
        entries: &[
            layout_entry(0, wgpu::BufferBindingType::Uniform),
            layout_entry(1, read(true)),
            layout_entry(2, read(true)),
            layout_entry(3, read(true)),
            layout_entry(4, read(false)),
            layout_entry(5, read(false)),
            layout_entry(6, read(false)),
        ],
    });
    let group = |params: &wgpu::Buffer| {
        let bound = [params, &nodes, &entries, &table, &points, &unused, &unused];
        let entries: Vec<_> = (0u32..)
            .zip(bound)
            .map(|(binding, b)| wgpu::BindGroupEntry {
                binding,
                resource: b.as_entire_binding(),
            })
            .collect();
        device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: None,
            layout: &layout,
            entries: &entries,
        })
    };
    let (whole, half) = (group(&whole), group(&half));
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("eval.wgsl"),
        source: wgpu::ShaderSource::Wgsl(shader(dim).into()),
    });
    let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: None,
        bind_group_layouts: &[Some(&layout)],
        immediate_size: 0,
    });
    let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some(&entry),
        layout: Some(&pipeline_layout),
        module: &module,
        entry_point: Some(&entry),
        compilation_options: wgpu::PipelineCompilationOptions {
            constants: &[("SAMPLES", per as f64), ("DERIVATIVES", 0.0)],
            zero_initialize_workgroup_memory: false,
        },
        cache: None,
    });
    let dispatch = |group: &wgpu::BindGroup, segments: usize| -> Duration {
        let mut encoder = device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_compute_pass(&Default::default());
            pass.set_pipeline(&pipeline);
            pass.set_bind_group(0, group, &[]);
            pass.dispatch_workgroups((segments as u32).div_ceil(TILE), 1, 1);
        }
        let command = encoder.finish();
        let t = Instant::now();
        let submission = queue.submit([command]);
        device
            .poll(wgpu::PollType::Wait {
                submission_index: Some(submission),
                timeout: None,
            })
            .expect("the dispatch finishes");
        t.elapsed()
    };
    let median = |mut t: Vec<Duration>| {
        t.sort();
        t[t.len() / 2]
    };
    dispatch(&whole, segments);
    instructions_mark("warm-up");
    let a = median((0..reps).map(|_| dispatch(&whole, segments)).collect());
    instructions_mark("whole");
    let b = median((0..reps).map(|_| dispatch(&half, segments / 2)).collect());
    instructions_mark("half");
    let rate = |t: Duration, n: usize| n as f64 / t.as_secs_f64() / 1e6;
    println!(
        "{entry} dim {dim} S {per}: whole {} samples {:.3} ms {:.0} M samples/s, half {} samples {:.3} ms {:.0} M samples/s, reps {reps}",
        samples(splines),
        a.as_secs_f64() * 1e3,
        rate(a, samples(splines)),
        samples(splines / 2),
        b.as_secs_f64() * 1e3,
        rate(b, samples(splines / 2)),
    );
}
