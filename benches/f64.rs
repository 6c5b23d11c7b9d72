//! Is an f64 kernel worth having? The same Hermite evaluation written in f32 and in f64
//! (one invocation per segment, S samples each, 2-D, positions stored in the kernel's own
//! precision), timed side by side on the adapter's device clock where it has one, else
//! from submit to done, against what `--precision f64` runs today, the CPU's f64
//! reference (`cpu::reference`) of as many segments; medians of interleaved runs. Needs
//! `SHADER_F64` (lavapipe offers it). `cargo bench --bench f64`.

use std::time::{Duration, Instant};

const SEGMENTS: u32 = 1 << 18;
const SAMPLES: u32 = 32;
const RUNS: usize = 9;

/// One kernel in precision `F` (`f32` or `f64`): per segment, control data (p0, p1, h m0,
/// h m1) from `nodes`, S samples written to `out`.
fn kernel(f: &str) -> String {
    format!(
        "
@group(0) @binding(0) var<storage, read> nodes: array<vec2<{f}>>;
@group(0) @binding(1) var<storage, read_write> out: array<vec2<{f}>>;
@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {{
    let g = id.x;
    if g >= {SEGMENTS}u {{ return; }}
    let p0 = nodes[4u * g];
    let d0 = nodes[4u * g + 1u];
    let d1 = nodes[4u * g + 2u];
    let p1 = nodes[4u * g + 3u];
    for (var j = 0u; j < {SAMPLES}u; j++) {{
        let u = {f}(j) / {f}({SAMPLES});
        let u2 = u * u;
        let u3 = u2 * u;
        let h0 = 2.0 * u3 - 3.0 * u2 + 1.0;
        let h1 = u3 - 2.0 * u2 + u;
        let h2 = u3 - u2;
        let h3 = -2.0 * u3 + 3.0 * u2;
        out[g * {SAMPLES}u + j] = h0 * p0 + h1 * d0 + h2 * d1 + h3 * p1;
    }}
}}
"
    )
}

fn main() {
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle());
    let Ok(adapter) = pollster::block_on(instance.request_adapter(&Default::default())) else {
        return eprintln!("SKIPPED: no adapter");
    };
    let info = adapter.get_info();
    if !adapter.features().contains(wgpu::Features::SHADER_F64) {
        return eprintln!("SKIPPED: {} has no SHADER_F64", info.name);
    }
    let timed = adapter.features().contains(wgpu::Features::TIMESTAMP_QUERY);
    let mut features = wgpu::Features::SHADER_F64;
    if timed {
        features |= wgpu::Features::TIMESTAMP_QUERY;
    }
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        required_features: features,
        required_limits: adapter.limits(),
        ..Default::default()
    }))
    .expect("a device");
    let run = |f: &str, bytes: u64| -> Box<dyn FnMut() -> Duration> {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: None,
            source: wgpu::ShaderSource::Wgsl(kernel(f).into()),
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: None,
            layout: None,
            module: &module,
            entry_point: Some("main"),
            compilation_options: Default::default(),
            cache: None,
        });
        let buffer = |size: u64| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: None,
                size,
                usage: wgpu::BufferUsages::STORAGE,
                mapped_at_creation: false,
            })
        };
        let nodes = buffer(u64::from(SEGMENTS) * 4 * 2 * bytes);
        let out = buffer(u64::from(SEGMENTS * SAMPLES) * 2 * bytes);
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: None,
            layout: &pipeline.get_bind_group_layout(0),
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: nodes.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: out.as_entire_binding(),
                },
            ],
        });
        let queries = timed.then(|| {
            device.create_query_set(&wgpu::QuerySetDescriptor {
                label: None,
                ty: wgpu::QueryType::Timestamp,
                count: 2,
            })
        });
        let resolve = device.create_buffer(&wgpu::BufferDescriptor {
            label: None,
            size: 16,
            usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let read = device.create_buffer(&wgpu::BufferDescriptor {
            label: None,
            size: 16,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let (device, queue) = (device.clone(), queue.clone());
        let period = f64::from(queue.get_timestamp_period());
        Box::new(move || {
            let mut encoder = device.create_command_encoder(&Default::default());
            {
                let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: None,
                    timestamp_writes: queries.as_ref().map(|q| wgpu::ComputePassTimestampWrites {
                        query_set: q,
                        beginning_of_pass_write_index: Some(0),
                        end_of_pass_write_index: Some(1),
                    }),
                });
                pass.set_pipeline(&pipeline);
                pass.set_bind_group(0, &group, &[]);
                pass.dispatch_workgroups(SEGMENTS / 64, 1, 1);
            }
            if let Some(q) = &queries {
                encoder.resolve_query_set(q, 0..2, &resolve, 0);
                encoder.copy_buffer_to_buffer(&resolve, 0, &read, 0, 16);
            }
            let t = Instant::now();
            queue.submit([encoder.finish()]);
            device.poll(wgpu::PollType::wait_indefinitely()).unwrap();
            let wall = t.elapsed();
            if queries.is_none() {
                return wall;
            }
            read.slice(..)
                .map_async(wgpu::MapMode::Read, |r| r.unwrap());
            device.poll(wgpu::PollType::wait_indefinitely()).unwrap();
            let view = read.get_mapped_range(..).expect("mapped");
            let ticks: [u64; 2] = bytemuck::pod_read_unaligned(&view[..16]);
            drop(view);
            read.unmap();
            Duration::from_secs_f64((ticks[1] - ticks[0]) as f64 * period / 1e9)
        })
    };
    // As many segments for the CPU: splines of 17 points (16 segments) each.
    let splines = (SEGMENTS / 16) as usize;
    let mut batch = hermite::Batch::new(2).unwrap();
    let mut v = 0.0f64;
    for _ in 0..splines {
        let p: Vec<f64> = (0..34)
            .map(|_| {
                v = (v * 1.618 + 0.31).fract();
                v
            })
            .collect();
        batch
            .push(&p, hermite::End::Natural, &hermite::Knots::Uniform)
            .unwrap();
    }
    let curves = hermite::solve(batch);
    let sampling = hermite::Sampling::per_segment(SAMPLES);
    let cpu = Box::new(move || {
        let t = Instant::now();
        let r = hermite::cpu::reference(&curves, &sampling, hermite::Derivatives::None).unwrap();
        let d = t.elapsed();
        std::hint::black_box(r);
        d
    }) as Box<dyn FnMut() -> Duration>;
    let mut kernels = [run("f32", 4), run("f64", 8), cpu];
    let mut times = [Vec::new(), Vec::new(), Vec::new()];
    for k in &mut kernels {
        k(); // compile and touch
    }
    for _ in 0..RUNS {
        for (k, t) in kernels.iter_mut().zip(&mut times) {
            t.push(k());
        }
    }
    let median = |t: &mut Vec<Duration>| {
        t.sort();
        t[t.len() / 2]
    };
    let [a, b, c] = times.map(|mut t| median(&mut t));
    let samples = f64::from(SEGMENTS * SAMPLES);
    println!(
        "{} ({}): {} segments x {} samples, 2-D, {} clock",
        info.name,
        info.driver_info,
        SEGMENTS,
        SAMPLES,
        if timed { "device" } else { "wall" }
    );
    println!(
        "f32 kernel: {:8.2} ms  {:7.0} M samples/s",
        a.as_secs_f64() * 1e3,
        samples / a.as_secs_f64() / 1e6
    );
    println!(
        "f64 kernel: {:8.2} ms  {:7.0} M samples/s",
        b.as_secs_f64() * 1e3,
        samples / b.as_secs_f64() / 1e6
    );
    println!(
        "cpu f64 reference ({} threads, into fresh memory): {:8.2} ms  {:7.0} M samples/s",
        rayon::current_num_threads(),
        c.as_secs_f64() * 1e3,
        samples / c.as_secs_f64() / 1e6
    );
    println!(
        "f64 / f32 kernel time: {:.2}; f64 kernel / cpu f64 reference time: {:.2}",
        b.as_secs_f64() / a.as_secs_f64(),
        b.as_secs_f64() / c.as_secs_f64()
    );
}
