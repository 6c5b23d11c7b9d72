//! The GPU against the f64 CPU reference (and against the fast f32 CPU path, its twin):
//! every end condition × knot spacing × dimension, sizes around the workgroup tile,
//! chunk boundaries inside splines, a batch larger than one storage binding, and the
//! command line end to end.

mod common;

use std::panic::{AssertUnwindSafe, catch_unwind};

use common::random::{Rng, mixed, uniform};
use hermite::check::F32_TOLERANCE;
use hermite::gpu::{Gpu, GpuOptions, Shape, Transfer};
use hermite::{
    Batch, ChunkOut, Curves, Derivatives, End, Error, Knots, Samples, Sampling, cpu, solve,
};
use hermite::{Extrapolate, Parameters};

use common::{assert_agree, assert_matches_reference};

/// Samples per segment tried throughout: 1, 2, an odd count, and the tile size.
const SAMPLE_COUNTS: [u32; 4] = [1, 2, 7, 64];

/// Evaluates on the GPU in every configuration (both kernel shapes, each over both memory
/// paths) and checks each result against the reference and the CPU path; returns the
/// result of the adapter's own configuration.
fn check(gpu: &Gpu, curves: &Curves, per: u32, derivatives: Derivatives, what: &str) -> Samples {
    let sampling = Sampling::PerSegment(per);
    let fast = cpu::evaluate(curves, &sampling, derivatives).unwrap();
    let own = (gpu.shape(), gpu.transfer());
    let mut result = None;
    common::for_each_configuration(gpu, |gpu, config| {
        let what = format!("{what}, {config}");
        let samples = gpu
            .evaluate(curves, &sampling, derivatives)
            .unwrap_or_else(|e| panic!("{what}: GPU evaluation failed: {e}"));
        assert_eq!(samples.layout.derivatives, derivatives, "{what}");
        assert_matches_reference(curves, &samples, &what);
        assert_agree(
            curves,
            &samples,
            &fast,
            F32_TOLERANCE,
            &format!("{what}, GPU vs CPU f32"),
        );
        if (gpu.shape(), gpu.transfer()) == own {
            result = Some(samples);
        }
    });
    result.expect("the adapter's own configuration is among them")
}

#[test]
fn adapter_is_named() {
    let Some(gpu) = common::gpu() else { return };
    let name = &gpu.info().name;
    println!("GPU tests on adapter: {}", gpu.describe());
    assert!(
        !name.trim().is_empty(),
        "the adapter has no name: {}",
        gpu.describe()
    );
    assert!(gpu.describe().contains(name.as_str()));
}

/// The five-point example (DESIGN.md §1): p(0.5) = (0.433036, 1.09375).
#[test]
fn five_point_example_known_answer() {
    let Some(gpu) = common::gpu() else { return };
    let mut batch = Batch::new(2).unwrap();
    batch
        .push(
            &[0.0, 0.0, 1.0, 2.0, 3.0, 3.0, 6.0, 3.0, 8.0, 0.0],
            End::Natural,
            &Knots::Uniform,
        )
        .unwrap();
    let curves = solve(batch);
    let samples = check(&gpu, &curves, 2, Derivatives::Second, "five-point example");
    assert_eq!(samples.layout.offsets, [0, 9]);
    let p = &samples.points[2..4];
    assert!((f64::from(p[0]) - 0.433036).abs() < 1e-5, "p(0.5) = {p:?}");
    assert!((f64::from(p[1]) - 1.09375).abs() < 1e-5, "p(0.5) = {p:?}");
    // The knots themselves are reproduced.
    for (i, want) in [[0.0, 0.0], [1.0, 2.0], [3.0, 3.0], [6.0, 3.0], [8.0, 0.0]]
        .iter()
        .enumerate()
    {
        let got = &samples.points[4 * i..4 * i + 2];
        assert!(
            (f64::from(got[0]) - want[0]).abs() < 1e-5
                && (f64::from(got[1]) - want[1]).abs() < 1e-5
        );
    }
}

/// Reads `floats` f32 back from a device buffer (here, only to check it).
fn read_back(gpu: &Gpu, buffer: &wgpu::Buffer, floats: usize) -> Vec<f32> {
    let d = gpu.device();
    let bytes = (floats * 4) as u64;
    let staging = d.create_buffer(&wgpu::BufferDescriptor {
        label: Some("test read-back"),
        size: bytes.max(4),
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut encoder = d.create_command_encoder(&Default::default());
    encoder.copy_buffer_to_buffer(buffer, 0, &staging, 0, bytes);
    gpu.queue().submit([encoder.finish()]);
    staging.map_async(wgpu::MapMode::Read, .., |r| r.unwrap());
    d.poll(wgpu::PollType::wait_indefinitely()).unwrap();
    let view = staging.get_mapped_range(..).unwrap();
    bytemuck::cast_slice::<u8, f32>(&view[..floats * 4]).to_vec()
}

/// Samples kept on the device are the bits `evaluate` reads back, per segment and at
/// parameters, in one chunk and in many, for every shape and memory path; their buffers
/// serve as storage and as vertex input.
#[test]
fn resident_samples_are_the_read_back_ones() {
    let Some(gpu) = common::gpu() else { return };
    let curves = solve(mixed(2, 40, 900));
    let mut rng = Rng::new(3);
    let lists: Vec<Vec<f64>> = (0..curves.len())
        .map(|s| {
            let x = curves.knots(s);
            (0..11)
                .map(|_| rng.uniform(x[0] - 0.5, x[x.len() - 1] + 0.5))
                .collect()
        })
        .collect();
    let at = Sampling::at(Parameters::from_lists(&lists).unwrap(), Extrapolate::Clamp);
    for (sampling, derivatives) in [
        (Sampling::per_segment(7), Derivatives::Second),
        (at, Derivatives::First),
    ] {
        for chunk in [None, Some(4099)] {
            let gpu = common::capped(&gpu, chunk);
            common::for_each_configuration(&gpu, |gpu, config| {
                let what = format!("{config}, chunks {chunk:?}, {:?}", sampling);
                let want = gpu.evaluate(&curves, &sampling, derivatives).unwrap();
                let got = gpu
                    .evaluate_resident(&curves, &sampling, derivatives)
                    .unwrap();
                assert_eq!(got.layout, want.layout, "{what}");
                let usage = got.points.usage();
                assert!(usage.contains(wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::VERTEX));
                let n = want.points.len();
                let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<u32>>();
                assert_eq!(
                    bits(&read_back(gpu, &got.points, n)),
                    bits(&want.points),
                    "{what}"
                );
                let pairs = [
                    (&got.derivatives, &want.derivatives),
                    (&got.second_derivatives, &want.second_derivatives),
                ];
                for (g, w) in pairs {
                    assert_eq!(g.is_some(), w.is_some(), "{what}");
                    if let (Some(g), Some(w)) = (g, w) {
                        assert_eq!(bits(&read_back(gpu, g, n)), bits(w), "{what}");
                    }
                }
            });
        }
    }
}

/// The async face (what the web page calls): `Gpu::open` and `Gpu::evaluate_async`, driven
/// here by `pollster`, give the blocking `Gpu::evaluate`'s samples bit for bit, chunked or
/// not, with both derivatives; `Gpu::done` then reports no fault.
#[test]
fn async_face_gives_the_blocking_samples() {
    let Some(gpu) = common::gpu() else { return };
    let opened = pollster::block_on(Gpu::open(&gpu.options())).unwrap();
    assert_eq!(opened.info().name, gpu.info().name);
    let curves = solve(mixed(3, 60, 901));
    let sampling = Sampling::per_segment(7);
    let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<u32>>();
    for chunk in [None, Some(4099)] {
        let gpu = common::capped(&opened, chunk);
        let want = gpu
            .evaluate(&curves, &sampling, Derivatives::Second)
            .unwrap();
        let got = pollster::block_on(gpu.evaluate_async(&curves, &sampling, Derivatives::Second))
            .unwrap();
        assert_eq!(got.layout, want.layout, "chunks {chunk:?}");
        assert_eq!(bits(&got.points), bits(&want.points), "chunks {chunk:?}");
        for (g, w) in [
            (&got.derivatives, &want.derivatives),
            (&got.second_derivatives, &want.second_derivatives),
        ] {
            assert_eq!(
                g.as_deref().map(bits),
                w.as_deref().map(bits),
                "chunks {chunk:?}"
            );
        }
        pollster::block_on(gpu.done()).unwrap();
    }
}

/// `evaluate_resident_into` evaluates moved curves into the buffers made for the first
/// ones (a renderer's frames, with no allocation): the buffers then hold the moved
/// curves' own samples, and curves that give another layout are refused.
#[test]
fn resident_buffers_are_evaluated_again() {
    let Some(gpu) = common::gpu() else { return };
    let sampling = Sampling::per_segment(5);
    let first = solve(uniform(2, 50, 8, 1));
    let moved = solve(uniform(2, 50, 8, 2));
    let held = gpu
        .evaluate_resident(&first, &sampling, Derivatives::First)
        .unwrap();
    gpu.evaluate_resident_into(&moved, &held).unwrap();
    let want = gpu.evaluate(&moved, &sampling, Derivatives::First).unwrap();
    let n = want.points.len();
    let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<u32>>();
    assert_eq!(bits(&read_back(&gpu, &held.points, n)), bits(&want.points));
    let d = held.derivatives.as_ref().unwrap();
    assert_eq!(
        bits(&read_back(&gpu, d, n)),
        bits(want.derivatives.as_ref().unwrap())
    );
    let other = solve(uniform(2, 50, 9, 1));
    let e = gpu
        .evaluate_resident_into(&other, &held)
        .unwrap_err()
        .to_string();
    assert!(e.contains("laid out for 50 splines"), "{e}");
}

/// SciPy's `test_small_dx`: 100 sorted random knots in [0, 1] (gaps from 1e-4 to 5e-2),
/// values 1e4 plus a random fraction. Rounding each point to f32 before subtracting would
/// lose about 3.6e-4 of the largest derivative (1 in 2 800); the packed p1 - p0, formed in
/// f64, keeps the derivatives to f32 precision on the GPU, per segment and at parameters,
/// and on the CPU path, under a check whose derivative scale does not include the points.
#[test]
fn close_points_far_from_zero_keep_their_derivatives() {
    let Some(gpu) = common::gpu() else { return };
    let mut rng = Rng::new(0);
    let mut x: Vec<f64> = (0..100).map(|_| rng.uniform(0.0, 1.0)).collect();
    x.sort_by(f64::total_cmp);
    let y: Vec<f64> = (0..100).map(|_| 1e4 + rng.uniform(0.0, 1.0)).collect();
    let mut batch = Batch::new(1).unwrap();
    batch
        .push(&y, End::NotAKnot, &Knots::Explicit(x.clone()))
        .unwrap();
    let curves = solve(batch);
    let largest = (0..99)
        .map(|k| curves.eval(0, x[k]).d1[0].abs())
        .fold(0.0, f64::max);
    let worst = |samples: &Samples, what: &str| {
        let reference =
            cpu::reference(&curves, &samples.layout.sampling, Derivatives::First).unwrap();
        let got = samples.derivatives.as_ref().unwrap();
        let want = reference.derivatives.as_ref().unwrap();
        let err = got
            .iter()
            .zip(want)
            .map(|(g, w)| (f64::from(*g) - w).abs())
            .fold(0.0, f64::max);
        assert!(
            err <= 1e-6 * largest,
            "{what}: derivative off by {err:e} of {largest:e}"
        );
    };
    let lists = vec![
        (0..400)
            .map(|_| rng.uniform(x[0], x[99]))
            .collect::<Vec<f64>>(),
    ];
    let at = Sampling::at(Parameters::from_lists(&lists).unwrap(), Extrapolate::Extend);
    for sampling in [Sampling::per_segment(8), at] {
        let fast = cpu::evaluate(&curves, &sampling, Derivatives::First).unwrap();
        worst(&fast, "cpu");
        assert_matches_reference(&curves, &fast, "cpu, small dx");
        common::for_each_configuration(&gpu, |gpu, config| {
            let samples = gpu
                .evaluate(&curves, &sampling, Derivatives::First)
                .unwrap();
            worst(&samples, &config);
            assert_matches_reference(&curves, &samples, &format!("{config}, small dx"));
        });
    }
}

/// The other slope rules (per-end pairs, pchip, akima, makima; `random::rules`) on the
/// GPU against the reference, every dimension, both kernel shapes and memory paths.
#[test]
fn every_slope_rule_on_the_gpu() {
    let Some(gpu) = common::gpu() else { return };
    for dim in 1..=4 {
        let batch = common::random::rules(dim, 64, 300 + dim as u64);
        let names: std::collections::HashSet<&str> =
            (0..batch.len()).map(|s| batch.end(s).name()).collect();
        assert_eq!(names.len(), 4, "{names:?}");
        let curves = solve(batch);
        for per in [1, 7, 32] {
            check(
                &gpu,
                &curves,
                per,
                Derivatives::Second,
                &format!("slope rules, dim {dim}, S = {per}"),
            );
        }
    }
}

/// `random::mixed` gives spline `i` end `i % 6` and spacing `(i / 6) % 4`: 48 splines
/// hold every one of the 24 combinations twice, in every dimension.
#[test]
fn every_end_condition_knot_spacing_and_dimension() {
    let Some(gpu) = common::gpu() else { return };
    for dim in 1..=4 {
        let batch = mixed(dim, 48, 100 + dim as u64);
        let mut seen = std::collections::HashSet::new();
        for s in 0..batch.len() {
            seen.insert((batch.end(s).name(), (s / 6) % 4));
        }
        assert_eq!(seen.len(), 24, "dim {dim}: combinations covered: {seen:?}");
        let curves = solve(batch);
        for per in SAMPLE_COUNTS {
            check(
                &gpu,
                &curves,
                per,
                Derivatives::Second,
                &format!("mixed, dim {dim}, S = {per}"),
            );
        }
        check(
            &gpu,
            &curves,
            5,
            Derivatives::None,
            &format!("mixed, dim {dim}, S = 5, no derivatives"),
        );
    }
}

/// One spline of `n` random points, end `random::ENDS[e]`, spacing `k % 4` (uniform,
/// chordal, centripetal, explicit), of a random magnitude from 1e-2 to 1e3.
fn push(batch: &mut Batch, rng: &mut Rng, n: usize, e: usize, k: usize) {
    let scale = 10f64.powf(rng.uniform(-2.0, 3.0));
    common::random::push(batch, rng, n, e, k, scale);
}

/// A batch of exactly `total` segments, in one of three shapes: one long spline; `total`
/// splines of one segment each (every segment a spline's last, so every one adds a final
/// sample); or splines of 1 to 9 segments with every end condition and spacing.
fn with_segments(dim: usize, total: usize, shape: usize, seed: u64) -> Curves {
    let mut rng = Rng::new(seed);
    let mut batch = Batch::new(dim).unwrap();
    match shape {
        0 => push(&mut batch, &mut rng, total + 1, 0, 0),
        1 => {
            for i in 0..total {
                // Periodic needs three points (three segments): skip it here.
                let e = [0, 1, 2, 4, 5][i % 5];
                push(&mut batch, &mut rng, 2, e, i / 5);
            }
        }
        _ => {
            let mut left = total;
            let mut i = 0;
            while left > 0 {
                let e = i % 6;
                let want = rng.int(1, 9).min(left);
                if common::random::ENDS[e] == "periodic" {
                    if want >= 3 {
                        push(&mut batch, &mut rng, want, e, i / 6); // n points, n segments
                        left -= want;
                    }
                } else {
                    push(&mut batch, &mut rng, want + 1, e, i / 6);
                    left -= want;
                }
                i += 1;
            }
        }
    }
    let curves = solve(batch);
    assert_eq!(curves.total_segments(), total);
    curves
}

/// The kernel tiles 64 segments per workgroup: 1, 63, 64, 65, 127, 128, 129 segments.
#[test]
fn sizes_around_the_workgroup_tile() {
    let Some(gpu) = common::gpu() else { return };
    let mut case = 0;
    for total in [1, 63, 64, 65, 127, 128, 129] {
        for shape in 0..3 {
            let dim = 1 + case % 4;
            let curves = with_segments(dim, total, shape, 1000 + case as u64);
            for per in SAMPLE_COUNTS {
                let what = format!("{total} segments, shape {shape}, dim {dim}, S = {per}");
                let samples = check(&gpu, &curves, per, Derivatives::Second, &what);
                assert_eq!(samples.len(), total * per as usize + curves.len(), "{what}");
            }
            check(
                &gpu,
                &curves,
                3,
                Derivatives::None,
                &format!("{total} segments, shape {shape}, no derivatives"),
            );
            case += 1;
        }
    }
}

/// The smallest chunk limit that holds one segment for (dim, S): its `S + 1` samples of
/// output, two nodes of control data (`layout::node_floats` f32 each), and the basis table
/// (`32 (S + 1)` bytes), which the evaluator holds to the same limit rounded down to
/// whole samples.
fn smallest_chunk(dim: usize, per: u32) -> u64 {
    let per = u64::from(per);
    let sample = 4 * dim as u64;
    ((per + 1) * sample)
        .max(8 * hermite::testing::gpu::node_floats(dim) as u64)
        .max((32 * (per + 1)).div_ceil(sample) * sample)
}

/// Small chunk limits split the batch inside splines, many times over: the result is laid
/// out exactly as the CPU path's and within tolerance of the reference.
#[test]
fn chunk_boundaries_inside_splines() {
    let Some(gpu) = common::gpu() else { return };
    for dim in 1..=4 {
        let curves = solve(mixed(dim, 14, 200 + dim as u64));
        for per in SAMPLE_COUNTS {
            let min = smallest_chunk(dim, per);
            for bytes in [
                min,
                min + 1,
                min + 4 * dim as u64 + 3,
                3 * min + 7,
                4099,
                65_537,
            ] {
                let what = format!("dim {dim}, S = {per}, chunks of at most {bytes} bytes");
                let gpu = common::capped(&gpu, Some(bytes));
                let samples = check(&gpu, &curves, per, Derivatives::Second, &what);
                // The chunks as evaluate_chunks hands them over: contiguous, in order,
                // within the limit, and (for small limits) starting inside splines.
                let (mut next, mut inside) = (0, 0);
                let mut sink = |c: &ChunkOut<'_>| {
                    assert_eq!(c.samples.start, next, "{what}: chunks out of order");
                    assert!(
                        c.samples.len() * dim * 4 <= bytes as usize,
                        "{what}: chunk too big"
                    );
                    assert_eq!(c.points.len(), c.samples.len() * dim);
                    assert_eq!(c.derivatives.map(<[f32]>::len), Some(c.points.len()));
                    let want = &samples.points[c.samples.start * dim..c.samples.end * dim];
                    assert_eq!(c.points, want, "{what}: chunk differs from evaluate()");
                    inside += usize::from(
                        samples
                            .layout
                            .offsets
                            .binary_search(&c.samples.start)
                            .is_err(),
                    );
                    next = c.samples.end;
                    Ok(())
                };
                let timings = gpu
                    .stream(
                        &curves,
                        &Sampling::PerSegment(per),
                        Derivatives::First,
                        &mut sink,
                    )
                    .unwrap();
                assert_eq!(next, samples.len(), "{what}: chunks do not cover the batch");
                if (samples.len() * dim * 4) as u64 > bytes {
                    assert!(timings.chunks > 1, "{what}: one chunk only");
                }
                if bytes < 5000 {
                    assert!(inside > 0, "{what}: no chunk starts inside a spline");
                }
            }
        }
    }
}

/// Chunk limits below one segment's needs are refused with an error, never a panic, and
/// limits at or above them give correct results.
#[test]
fn tiny_chunk_limits_are_refused_or_work_never_panic() {
    let Some(gpu) = common::gpu() else { return };
    let mut panics = Vec::new();
    let mut refused_above_output = Vec::new();
    for dim in 1..=4 {
        let curves = solve(uniform(dim, 2, 5, 300 + dim as u64));
        for per in [1, 2, 7] {
            for bytes in (0..=8).chain((12..=100).step_by(4)).chain([69, 71, 73]) {
                let what = format!("dim {dim}, S = {per}, chunks of at most {bytes} bytes");
                let options = match gpu.options().with_max_chunk_bytes(bytes) {
                    Ok(options) => options,
                    Err(Error::Invalid(m)) if bytes == 0 => {
                        assert!(!m.is_empty() && !m.contains('\n'), "{what}: {m:?}");
                        continue;
                    }
                    Err(e) => panic!("{what}: refused when built: {e:?}"),
                };
                let gpu = gpu.share(&options).unwrap();
                match catch_unwind(AssertUnwindSafe(|| {
                    gpu.evaluate(&curves, &Sampling::PerSegment(per), Derivatives::First)
                })) {
                    Err(p) => {
                        let m = p
                            .downcast_ref::<String>()
                            .cloned()
                            .or_else(|| p.downcast_ref::<&str>().map(|s| (*s).to_owned()))
                            .unwrap_or_default();
                        panics.push(format!("{what}: panicked: {m}"));
                    }
                    Ok(Ok(samples)) => assert_matches_reference(&curves, &samples, &what),
                    Ok(Err(Error::Invalid(m))) => {
                        assert!(!m.is_empty() && !m.contains('\n'), "{what}: {m:?}");
                        if bytes >= smallest_chunk(dim, per) {
                            panics.push(format!("{what}: refused although it is enough: {m}"));
                        } else if bytes >= u64::from(per + 1) * dim as u64 * 4
                            && bytes >= 8 * hermite::testing::gpu::node_floats(dim) as u64
                        {
                            refused_above_output.push(what);
                        }
                    }
                    Ok(Err(e)) => panics.push(format!("{what}: unexpected error {e:?}")),
                }
            }
        }
    }
    if !refused_above_output.is_empty() {
        eprintln!(
            "note: {} limits that hold one segment's output and nodes were refused (the basis \
             table is held to the same limit), e.g. {}",
            refused_above_output.len(),
            refused_above_output[0]
        );
    }
    assert!(
        panics.is_empty(),
        "{} cases failed:\n{}",
        panics.len(),
        panics.join("\n")
    );
}

/// A 2-D batch larger than three lavapipe storage bindings (128 MiB each, 16.7 M
/// `vec2<f32>` samples): 115 000 splines × 15 segments × 32 + 1 = 55.3 M samples.
/// On an adapter with larger bindings the chunk limit is set to lavapipe's.
#[test]
fn batch_larger_than_three_storage_bindings() {
    let Some(gpu) = common::gpu() else { return };
    const LAVAPIPE_BINDING: u64 = 128 << 20;
    let binding = gpu
        .limits()
        .max_storage_buffer_binding_size
        .min(gpu.limits().max_buffer_size);
    let gpu = common::capped(&gpu, Some(LAVAPIPE_BINDING.min(binding)));
    let t = std::time::Instant::now();
    let curves = solve(uniform(2, 115_000, 16, 42));
    let per = 32;
    let sampling = Sampling::PerSegment(per);
    let layout = hermite::Layout::new(&curves, &sampling, Derivatives::First).unwrap();
    let mut samples = Samples::zeroed(layout).unwrap();
    assert_eq!(samples.len(), 115_000 * (15 * 32 + 1));
    let (points, derivs) = (&mut samples.points, samples.derivatives.as_mut().unwrap());
    let mut next = 0;
    let mut sink = |c: &ChunkOut<'_>| {
        assert_eq!(c.samples.start, next, "chunks out of order");
        next = c.samples.end;
        points[c.samples.start * 2..c.samples.end * 2].copy_from_slice(c.points);
        derivs[c.samples.start * 2..c.samples.end * 2].copy_from_slice(c.derivatives.unwrap());
        Ok(())
    };
    let timings = gpu
        .stream(&curves, &sampling, Derivatives::First, &mut sink)
        .unwrap();
    let gpu_time = t.elapsed();
    assert_eq!(next, samples.len());
    assert!(
        timings.chunks >= 3,
        "{} chunks for {} samples",
        timings.chunks,
        samples.len()
    );
    assert_matches_reference(&curves, &samples, "55 M samples");
    let fast = cpu::evaluate(&curves, &Sampling::PerSegment(per), Derivatives::First).unwrap();
    assert_agree(
        &curves,
        &samples,
        &fast,
        F32_TOLERANCE,
        "55 M samples, GPU vs CPU f32",
    );
    // The other kernel shape over the staging path (what discrete GPUs take), through
    // `evaluate`, agrees with the CPU path as well.
    let own = gpu.shape();
    let other = if own == Shape::Lanes {
        Shape::Tiles
    } else {
        Shape::Lanes
    };
    let options = gpu
        .options()
        .with_shape(other)
        .with_transfer(Transfer::Staging);
    let gpu = gpu.share(&options).unwrap();
    drop(samples);
    let other = gpu
        .evaluate(&curves, &sampling, Derivatives::First)
        .unwrap();
    assert_agree(
        &curves,
        &other,
        &fast,
        F32_TOLERANCE,
        &format!(
            "55 M samples, {:?} kernel, staging, vs CPU f32",
            gpu.shape()
        ),
    );
    eprintln!(
        "{} samples in {} chunks ({own:?} kernel): solve + GPU {:.2} s, total {:.2} s",
        other.len(),
        timings.chunks,
        gpu_time.as_secs_f64(),
        t.elapsed().as_secs_f64()
    );
}

/// `hermite eval --backend gpu` and `--backend cpu` write the same rows, within tolerance,
/// in every output format.
#[test]
fn command_line_gpu_matches_cpu_in_every_format() {
    let Some(_gpu) = common::gpu() else { return };
    let dir = common::temp_dir();
    for dim in [1, 2, 3] {
        let batch = mixed(dim, 36, 500 + dim as u64);
        let input = dir.path().join(format!("input{dim}.json"));
        let curves = common::write_input(&input, &batch, common::mixed_knots);
        let per = 7;
        let run = |backend: &str, name: &str| {
            let out = dir.path().join(name);
            let o = common::hermite(
                &[
                    "eval",
                    input.to_str().unwrap(),
                    "-o",
                    out.to_str().unwrap(),
                    "--samples",
                    "7",
                    "--derivatives",
                    "2",
                    "--backend",
                    backend,
                ],
                &[],
            );
            common::assert_success(&o, &format!("eval --backend {backend} -o {name}"));
            let log = String::from_utf8_lossy(&o.stderr);
            if backend == "cpu" {
                assert!(log.contains(" on cpu "), "{log}");
            } else {
                assert!(
                    !log.contains(" on cpu "),
                    "--backend gpu ran on the CPU: {log}"
                );
            }
            out
        };
        // CSV.
        let (grows, gpu_csv) = common::read_csv(&run("gpu", &format!("gpu{dim}.csv")), dim, per);
        let (crows, cpu_csv) = common::read_csv(&run("cpu", &format!("cpu{dim}.csv")), dim, per);
        assert_eq!(
            grows, crows,
            "dim {dim}: csv spline, segment and t columns differ"
        );
        assert_matches_reference(&curves, &gpu_csv, &format!("dim {dim}: gpu.csv"));
        assert_agree(
            &curves,
            &gpu_csv,
            &cpu_csv,
            F32_TOLERANCE,
            &format!("dim {dim}: csv"),
        );
        // JSON.
        let (gt, gpu_json) = common::read_json(&run("gpu", &format!("gpu{dim}.json")), dim, per);
        let (ct, cpu_json) = common::read_json(&run("cpu", &format!("cpu{dim}.json")), dim, per);
        assert_eq!(gt, ct, "dim {dim}: json t differs");
        assert_eq!(gpu_json, gpu_csv, "dim {dim}: gpu.json and gpu.csv differ");
        assert_agree(
            &curves,
            &gpu_json,
            &cpu_json,
            F32_TOLERANCE,
            &format!("dim {dim}: json"),
        );
        // NPY.
        let gpu_npy = common::read_npy_samples(&run("gpu", &format!("gpu{dim}.npy")), dim, per);
        let cpu_npy = common::read_npy_samples(&run("cpu", &format!("cpu{dim}.npy")), dim, per);
        assert_eq!(gpu_npy, gpu_csv, "dim {dim}: gpu.npy and gpu.csv differ");
        assert_eq!(cpu_npy, cpu_csv, "dim {dim}: cpu.npy and cpu.csv differ");
        assert_agree(
            &curves,
            &gpu_npy,
            &cpu_npy,
            F32_TOLERANCE,
            &format!("dim {dim}: npy"),
        );
        // The segment and t columns are the knot parameters of DESIGN.md §3: exactly so in
        // CSV (Rust parses the shortest round-trip text exactly); within an ulp or two in
        // JSON (read back with serde_json, whose default float parsing is not exact).
        let mut rows = grows.iter();
        for (s, t) in gt.iter().enumerate() {
            assert_eq!(t.len(), curves.segments(s) * per as usize + 1);
            for ((segment, want), got) in gpu_csv.layout.parameters(&curves, s).zip(t) {
                let (rs, rk, rt) = rows.next().expect("a csv row per sample");
                assert_eq!((*rs, *rk), (s, segment), "csv spline and segment columns");
                assert_eq!(rt.parse::<f64>().unwrap(), want, "csv t of spline {s}");
                assert!(
                    (got - want).abs() <= 1e-15 * want.abs().max(1.0),
                    "json t of spline {s}"
                );
            }
            // The final sample sits on the last knot (for periodic: where the loop closes).
            let x = curves.knots(s);
            let last = &grows[gpu_csv.layout.offsets[s + 1] - 1];
            assert_eq!(last.2.parse::<f64>().unwrap(), x[x.len() - 1], "spline {s}");
        }
        assert!(rows.next().is_none(), "more csv rows than samples");
    }
}

/// A caller's own device (a renderer's, say), opened without `MAPPABLE_PRIMARY_BUFFERS`:
/// `Gpu::from_device` evaluates on it over the staging path (and refuses the mapped one),
/// matches the reference, and leaves the device usable by its owner.
#[test]
fn a_callers_device_evaluates_over_staging() {
    let Some(ours) = common::gpu() else { return };
    let name = ours.info().name.clone();
    drop(ours);
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
    desc.backends = wgpu::Backends::all();
    let instance = wgpu::Instance::new(desc);
    let adapter = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()))
        .into_iter()
        .find(|a| a.get_info().name == name)
        .expect("the adapter the tests use");
    let (device, queue) =
        pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor::default())).unwrap();
    let gpu = Gpu::from_device(device.clone(), queue.clone(), &GpuOptions::DEFAULT).unwrap();
    assert_eq!(gpu.transfer(), Transfer::Staging, "{}", gpu.describe());
    // Asked to map its storage buffers, it refuses when the `Gpu` is made.
    let mapped = GpuOptions::DEFAULT.with_transfer(Transfer::Mapped);
    match Gpu::from_device(device.clone(), queue.clone(), &mapped) {
        Err(Error::Invalid(m)) => assert!(m.contains("cannot map storage buffers"), "{m}"),
        other => panic!(
            "expected the mapped transfer refused, got {:?}",
            other.map(|g| g.describe())
        ),
    }
    let curves = solve(mixed(3, 30, 77));
    let samples = gpu
        .evaluate(&curves, &Sampling::PerSegment(9), Derivatives::First)
        .unwrap();
    assert_matches_reference(&curves, &samples, "a caller's device");
    drop(gpu);
    // The owner's device and queue still work.
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("the caller's"),
        size: 64,
        usage: wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    queue.write_buffer(&buffer, 0, &[1; 64]);
    queue.submit([]);
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .expect("the caller's device is still usable");
}

/// Parameters per spline for `--at`: every knot, both ends, and random parameters within
/// and up to 30 % of the span beyond the knots; every fifth spline has none.
fn parameters_for(curves: &Curves, seed: u64) -> Parameters {
    let mut rng = Rng::new(seed);
    let lists: Vec<Vec<f64>> = (0..curves.len())
        .map(|s| {
            if s % 5 == 4 {
                return Vec::new();
            }
            let x = curves.knots(s);
            let (a, b) = (x[0], x[x.len() - 1]);
            let mut l = x.to_vec();
            for _ in 0..rng.int(0, 12) {
                l.push(rng.uniform(a - 0.3 * (b - a), b + 0.3 * (b - a)));
            }
            l.reverse();
            l
        })
        .collect();
    Parameters::from_lists(&lists).unwrap()
}

/// Evaluation at given parameters: at the knots, the ends, inside and outside, under every
/// extrapolation mode, every end condition and knot spacing, dims 1 to 4, with second
/// derivatives; the GPU in every configuration against the reference and the CPU path, in
/// one chunk and in many (a limit of 4 KiB per binding).
#[test]
fn at_given_parameters_every_mode_and_configuration() {
    let Some(gpu) = common::gpu() else { return };
    for dim in 1..=4 {
        let curves = solve(mixed(dim, 48, 700 + dim as u64));
        let parameters = parameters_for(&curves, dim as u64);
        for extrapolate in [Extrapolate::Extend, Extrapolate::Clamp, Extrapolate::Nan] {
            let sampling = Sampling::at(parameters.clone(), extrapolate);
            let what = format!("dim {dim}, {extrapolate:?}");
            let fast = cpu::evaluate(&curves, &sampling, Derivatives::Second).unwrap();
            assert_matches_reference(&curves, &fast, &format!("{what}, cpu"));
            for cap in [None, Some(4096)] {
                let gpu = common::capped(&gpu, cap);
                common::for_each_configuration(&gpu, |gpu, config| {
                    let what = format!("{what}, {config}, chunk limit {cap:?}");
                    let mut chunks = 0;
                    let mut count = |_: &ChunkOut<'_>| {
                        chunks += 1;
                        Ok(())
                    };
                    gpu.stream(&curves, &sampling, Derivatives::None, &mut count)
                        .unwrap();
                    if cap.is_some() {
                        assert!(chunks > 3, "{what}: {chunks} chunks");
                    }
                    let got = gpu
                        .evaluate(&curves, &sampling, Derivatives::Second)
                        .unwrap();
                    assert_matches_reference(&curves, &got, &what);
                    assert_agree(&curves, &got, &fast, F32_TOLERANCE, &what);
                });
            }
        }
    }
}

/// Parameters far from zero in short segments (knots near 1e4, 1e-2 apart) keep their
/// place on the GPU: its knots and parameters are f32 pairs.
#[test]
fn at_parameters_far_from_zero() {
    let Some(gpu) = common::gpu() else { return };
    let mut batch = Batch::new(1).unwrap();
    let knots: Vec<f64> = (0..12).map(|i| 1e4 + 1e-2 * f64::from(i)).collect();
    let points: Vec<f64> = (0..12).map(|i| f64::from(i * i % 7)).collect();
    batch
        .push(&points, End::NotAKnot, &Knots::Explicit(knots.clone()))
        .unwrap();
    let curves = solve(batch);
    let ts: Vec<f64> = (0..=220)
        .map(|i| 1e4 + 0.11 * f64::from(i) / 220.0 - 0.0005)
        .collect();
    let sampling = Sampling::at(Parameters::from_lists(&[ts]).unwrap(), Extrapolate::Extend);
    let got = gpu
        .evaluate(&curves, &sampling, Derivatives::First)
        .unwrap();
    assert_matches_reference(&curves, &got, "parameters near 1e4, 1e-2 apart");
}

/// Each segment's sample count in a layout placed within a tolerance.
fn counts(layout: &hermite::Layout) -> Vec<usize> {
    let placement = layout.placement.as_ref().expect("placed");
    placement.segments.windows(2).map(|w| w[1] - w[0]).collect()
}

/// How far the device's counts are from the CPU's, segment by segment: [same, one apart,
/// further].
fn count_gaps(device: &hermite::Layout, host: &hermite::Layout) -> [usize; 3] {
    let mut gaps = [0; 3];
    for (a, b) in counts(device).into_iter().zip(counts(host)) {
        gaps[a.abs_diff(b).min(2)] += 1;
    }
    gaps
}

/// Sampling by tolerance on the device (count, prefix sum, place), on every end condition
/// and knot spacing in dims 1 to 4, near-straight, cusp-like, tiny and huge splines: every
/// polyline within T of its curve (checked densely in f64 at the parameters the device
/// placed), every value and derivative within tolerance of the reference there, each
/// segment's count the CPU path's but for a few (f32 and f64 decide alike except where a
/// piece's bound is within rounding of the threshold; such a tie changes the rest of that
/// segment's walk, which can move its count by more than one), and the same
/// bits in one chunk as under a cap that cuts the batch into many chunks and each chunk's
/// output into many windows.
#[test]
fn tolerance_placed_on_the_device() {
    let Some(gpu) = common::gpu() else { return };
    let mut gaps = [0; 3];
    for (what, batch, tolerances) in common::tolerance_cases() {
        let curves = solve(batch);
        for t in tolerances {
            let what = format!("{what}, T = {t:e}");
            let sampling = Sampling::Tolerance(t);
            let got = gpu
                .evaluate(&curves, &sampling, Derivatives::Second)
                .unwrap();
            got.layout.check_matches(&curves).unwrap();
            assert_matches_reference(&curves, &got, &what);
            let (far, spline) = hermite::check::polyline_distance(&curves, &got.layout).unwrap();
            assert!(
                far <= t * (1.0 + 1e-9),
                "{what}: distance {far:e} at spline {spline}"
            );
            let host = hermite::Layout::new(&curves, &sampling, Derivatives::None).unwrap();
            let g = count_gaps(&got.layout, &host);
            assert!(
                g[1] + g[2] <= g[0] / 50,
                "{what}: counts apart from the CPU's: {g:?}"
            );
            (0..3).for_each(|i| gaps[i] += g[i]);
            let gpu = common::capped(&gpu, Some(4096));
            let cut = gpu
                .evaluate(&curves, &sampling, Derivatives::Second)
                .unwrap();
            assert_eq!(cut.layout, got.layout, "{what}: layouts under a chunk cap");
            assert_eq!(cut.points, got.points, "{what}: points under a chunk cap");
            assert_eq!(cut.derivatives, got.derivatives, "{what}: derivatives");
            assert_eq!(
                cut.second_derivatives, got.second_derivatives,
                "{what}: second"
            );
        }
    }
    eprintln!(
        "device counts against the CPU's: {} equal, {} one apart, {} further",
        gaps[0], gaps[1], gaps[2]
    );
    assert!(
        gaps[2] * 1000 <= gaps[0],
        "counts more than one apart: {gaps:?}"
    );
}

/// More than a million segments in one chunk: a prefix sum of three levels (1024 values a
/// block), whose every start the counts (their differences) check against the CPU's.
#[test]
fn tolerance_scan_over_a_million_segments() {
    let Some(gpu) = common::gpu() else { return };
    let curves = solve(uniform(2, 75_000, 16, 5));
    assert!(curves.total_segments() > 1 << 20);
    let sampling = Sampling::Tolerance(1e-2);
    let got = gpu.evaluate(&curves, &sampling, Derivatives::None).unwrap();
    got.layout.check_matches(&curves).unwrap();
    let host = hermite::Layout::new(&curves, &sampling, Derivatives::None).unwrap();
    let g = count_gaps(&got.layout, &host);
    eprintln!("device counts against the CPU's: {g:?} (equal, one apart, further)");
    assert!(
        g[1] + g[2] <= g[0] / 1000 && g[2] * 10_000 <= g[0],
        "the device's counts are the CPU's but for a few: {g:?}"
    );
}

/// A tolerance that would need more than 65 536 samples in a segment is one error naming
/// the spline and segment (from the host: a walk that long is deferred to it); segments
/// needing over 8 000 samples are placed and evaluated on the host, exactly as the CPU
/// path places them.
#[test]
fn tolerance_too_fine_for_the_device() {
    let Some(gpu) = common::gpu() else { return };
    let curves = solve(uniform(2, 3, 5, 8));
    for (t, says) in [
        (1e-30, "needs more than 65536 samples"),
        (1e-12, "more than 65536"),
    ] {
        let e = gpu
            .evaluate(&curves, &Sampling::Tolerance(t), Derivatives::None)
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("spline 0: segment 0 needs") && e.contains(says),
            "{t}: {e}"
        );
    }
    // Over 8 000 samples a segment: more than the device's walk may take (its
    // LANE_WORK), so the host places these segments.
    let sampling = Sampling::Tolerance(1e-10);
    let got = gpu
        .evaluate(&curves, &sampling, Derivatives::Second)
        .unwrap();
    let host = hermite::Layout::new(&curves, &sampling, Derivatives::None).unwrap();
    assert!(
        counts(&host).iter().all(|&n| n > 8000),
        "{:?}",
        counts(&host)
    );
    assert_eq!(
        counts(&got.layout),
        counts(&host),
        "placed on the host, as the CPU path"
    );
    assert_matches_reference(&curves, &got, "deferred");
    let (far, _) = hermite::check::polyline_distance(&curves, &got.layout).unwrap();
    assert!(far <= 1e-10, "{far:e}");
}

/// Invocations that loop long (one spline's run of 200 000 parameters in `at_lanes`, 60 000
/// samples per segment) are not cut short: llvmpipe ends an invocation's loops after 65 535
/// iterations in all. Both wrote wrong samples on lavapipe before runs were capped and
/// lanes gave way to tiles past 16 384 samples a segment.
#[test]
fn long_invocations_are_not_cut_short() {
    let Some(gpu) = common::gpu() else { return };
    let curves = solve(uniform(2, 1, 5, 12));
    let ts: Vec<f64> = (0..200_000)
        .map(|i| 4.0 * f64::from(i) / 200_000.0)
        .collect();
    let sampling = Sampling::at(Parameters::from_lists(&[ts]).unwrap(), Extrapolate::Extend);
    common::for_each_configuration(&gpu, |gpu, config| {
        let got = gpu.evaluate(&curves, &sampling, Derivatives::None).unwrap();
        assert_matches_reference(&curves, &got, &format!("200 000 parameters, {config}"));
        let got = gpu
            .evaluate(&curves, &Sampling::PerSegment(60_000), Derivatives::None)
            .unwrap();
        assert_matches_reference(&curves, &got, &format!("S = 60 000, {config}"));
    });
    // Past 65 000 a CPU adapter refuses rather than write a partial result.
    let big = gpu.evaluate(&curves, &Sampling::PerSegment(300_000), Derivatives::None);
    if gpu.info().device_type == wgpu::DeviceType::Cpu {
        let e = big.unwrap_err().to_string();
        assert!(
            e.contains("at most 65000") && e.contains("--backend cpu"),
            "{e}"
        );
    } else {
        assert_matches_reference(&curves, &big.unwrap(), "S = 300 000");
    }
}

/// `hermite eval --backend gpu --tolerance T` through the binary: the device's placement in
/// every format, the CSV and JSON `t` equal to `OUT.t.npy`, the samples those of
/// `Gpu::evaluate` (the same layout), within tolerance of the reference at their `t`.
#[test]
fn tolerance_on_the_device_through_the_command_line() {
    let Some(gpu) = common::gpu() else { return };
    let dir = common::temp_dir();
    let input = dir.path().join("in.json");
    let curves = common::write_input(&input, &mixed(2, 24, 41), common::mixed_knots);
    let sampling = Sampling::Tolerance(1e-4);
    let want = gpu.evaluate(&curves, &sampling, Derivatives::None).unwrap();
    let run = |out: &str| {
        let path = dir.path().join(out);
        let o = common::hermite(
            &[
                "eval",
                input.to_str().unwrap(),
                "-o",
                path.to_str().unwrap(),
                "--tolerance",
                "1e-4",
                "--backend",
                "gpu",
            ],
            &[],
        );
        common::assert_success(&o, out);
        path
    };
    let npy = run("out.npy");
    let (descr, shape, data) = common::read_npy(&npy.with_file_name("out.t.npy"));
    assert_eq!((descr.as_str(), shape.clone()), ("<f8", vec![want.len()]));
    let t: Vec<f64> = data
        .chunks(8)
        .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
        .collect();
    let placed = want.layout.placement.as_ref().unwrap();
    assert_eq!(
        t,
        placed.parameters.values(),
        "OUT.t.npy is the device's placement"
    );
    let (_, _, points) = common::read_npy(&npy);
    let points: Vec<f32> = points
        .chunks(4)
        .map(|b| f32::from_le_bytes(b.try_into().unwrap()))
        .collect();
    assert_eq!(
        points, want.points,
        "the binary writes what Gpu::evaluate gives"
    );
    let written = Samples {
        layout: want.layout.clone(),
        points,
        derivatives: None,
        second_derivatives: None,
    };
    assert_matches_reference(&curves, &written, "the binary's samples at their t");
    let csv = std::fs::read_to_string(run("out.csv")).unwrap();
    let column: Vec<f64> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(2).unwrap().parse().unwrap())
        .collect();
    assert_eq!(column, t, "the CSV t column");
    let json: serde_json::Value = common::parse_json_output(&run("out.json"));
    let json_t: Vec<f64> = json["splines"]
        .as_array()
        .unwrap()
        .iter()
        .flat_map(|s| {
            s["t"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_f64().unwrap())
        })
        .collect();
    assert_eq!(json_t.len(), t.len(), "the JSON t");
    for (a, b) in json_t.iter().zip(&t) {
        assert!(
            (a - b).abs() <= 4e-16 * b.abs(),
            "the JSON t: {a} against {b}"
        );
    }
}

/// Far outside the knots (|t| up to 1e13, where the Hermite weights, growing as u^3,
/// overflow f32 before the value does) the GPU, in every configuration, gives the CPU's
/// f32 value wherever that is finite, in every dimension, end condition and knot spacing:
/// within 1e-5 of the size of the terms of the cubic in u (their sum cancels).
#[test]
fn at_far_outside_the_knots_every_dimension() {
    let Some(gpu) = common::gpu() else { return };
    let far = [1e2, 1e5, 1e8, 1e10, 1e11, 1e12, 3e12, 5e12, 1e13];
    for dim in 1..=4 {
        let curves = solve(mixed(dim, 24, 900 + dim as u64));
        let lists: Vec<Vec<f64>> = (0..curves.len())
            .map(|s| {
                let x = curves.knots(s);
                let (first, last) = (x[0], x[x.len() - 1]);
                far.iter().flat_map(|&d| [last + d, first - d]).collect()
            })
            .collect();
        let sampling = Sampling::at(Parameters::from_lists(&lists).unwrap(), Extrapolate::Extend);
        let want = cpu::evaluate(&curves, &sampling, Derivatives::Second).unwrap();
        // Per sample and coordinate, the size of the cubic's terms in the end segment,
        // for the value and its two derivatives.
        let mut sizes = Vec::new();
        for (s, ts) in lists.iter().enumerate() {
            let (x, p, m) = (curves.knots(s), curves.points(s), curves.slopes(s));
            for &t in ts {
                let k = if t < x[0] { 0 } else { x.len() - 2 };
                let h = x[k + 1] - x[k];
                let u = ((t - x[k]) / h).abs();
                for c in 0..dim {
                    let dp = (p[(k + 1) * dim + c] - p[k * dim + c]).abs();
                    let (d0, d1) = ((h * m[k * dim + c]).abs(), (h * m[(k + 1) * dim + c]).abs());
                    let (c2, c3) = (3.0 * dp + 2.0 * d0 + d1, 2.0 * dp + d0 + d1);
                    sizes.push([
                        u.powi(3) * c3 + u * u * c2 + u * d0 + p[k * dim + c].abs(),
                        (3.0 * u * u * c3 + 2.0 * u * c2 + d0) / h,
                        (6.0 * u * c3 + 2.0 * c2) / (h * h),
                    ]);
                }
            }
        }
        let mut finite = 0;
        common::for_each_configuration(&gpu, |gpu, config| {
            let got = gpu
                .evaluate(&curves, &sampling, Derivatives::Second)
                .unwrap();
            let arrays = [
                (&got.points, &want.points),
                (
                    got.derivatives.as_ref().unwrap(),
                    want.derivatives.as_ref().unwrap(),
                ),
                (
                    got.second_derivatives.as_ref().unwrap(),
                    want.second_derivatives.as_ref().unwrap(),
                ),
            ];
            for (order, (got, want)) in arrays.into_iter().enumerate() {
                for (i, (&g, &w)) in got.iter().zip(want).enumerate() {
                    if !w.is_finite() {
                        continue;
                    }
                    finite += 1;
                    let size = sizes[i][order];
                    assert!(
                        (f64::from(g) - f64::from(w)).abs() <= 1e-5 * size,
                        "dim {dim}, {config}, order {order}, value {i}: gpu {g:e}, cpu {w:e}, \
                         terms {size:e}"
                    );
                }
            }
        });
        assert!(finite > 0, "dim {dim}: some values fit f32");
    }
}
