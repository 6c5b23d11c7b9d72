//! Criterion benchmarks: the slope solve, the fast CPU evaluation, and the GPU kernel,
//! on the benchmark batch of DESIGN.md §4 (100 000 splines × 16 points, 2-D; 32 samples
//! per segment).
//! `cargo bench`; `hermite bench` reports the same phases against measured ceilings.

#![expect(
    missing_docs,
    reason = "criterion_main! generates an undocumented main"
)]

use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};
use hermite::gpu::{Gpu, GpuOptions, Kernel};
use hermite::{Derivatives, Layout, Sampling};
use std::time::{Duration, Instant};

use hermite::testing::random;

const SPLINES: usize = 100_000;
const POINTS: usize = 16;
const SAMPLES: u32 = 32;

fn solve(c: &mut Criterion) {
    let batch = random::uniform(2, SPLINES, POINTS, 1);
    let mut g = c.benchmark_group("solve");
    g.throughput(Throughput::Elements((SPLINES * POINTS) as u64));
    g.sample_size(20);
    g.bench_function("100k x 16 natural 2d, fresh memory", |b| {
        b.iter_batched(|| batch.clone(), hermite::solve, BatchSize::LargeInput)
    });
    let mut spare = hermite::solve(batch.clone()).into_spare();
    // Timed by hand: the solve only, not handing the memory back (which frees the batch).
    g.bench_function("100k x 16 natural 2d, reusing memory", |b| {
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            for _ in 0..iters {
                let batch = batch.clone();
                let t = Instant::now();
                let curves = hermite::solve_reusing(batch, std::mem::take(&mut spare));
                total += t.elapsed();
                spare = curves.into_spare();
            }
            total
        })
    });
    g.finish();
}

fn evaluate(c: &mut Criterion) {
    let curves = hermite::solve(random::uniform(2, SPLINES, POINTS, 1));
    let sampling = Sampling::per_segment(SAMPLES);
    let layout = Layout::new(&curves, &sampling, Derivatives::None).unwrap();
    let total = layout.len();
    let mut out = vec![0f32; layout.floats()];
    let mut g = c.benchmark_group("evaluate");
    g.throughput(Throughput::Elements(total as u64));
    g.sample_size(10);
    g.bench_function("cpu f32, touched memory", |b| {
        b.iter(|| hermite::cpu::evaluate_into(&curves, &layout, &mut out, None, None).unwrap())
    });
    match GpuOptions::from_env().and_then(|o| Gpu::with_options(&o)) {
        Ok(gpu) => {
            g.bench_function(format!("gpu kernel on {}", gpu.info().name), |b| {
                b.iter(|| gpu.time_kernel(&curves, &sampling, Kernel::Eval).unwrap())
            });
        }
        Err(e) => eprintln!("SKIPPED gpu kernel benchmark: {e}"),
    }
    g.finish();
}

criterion_group!(benches, solve, evaluate);
criterion_main!(benches);
