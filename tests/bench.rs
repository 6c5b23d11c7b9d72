//! `hermite bench` end to end on a small batch: one JSON object per backend with every
//! field the performance issue asks for, sane values, `--chunk-mib` honoured, and bad
//! options refused with one line. (Speed itself is never asserted: that is the benchmark's
//! job, not the test suite's.)

mod common;

use serde_json::Value;

use common::{assert_success, hermite, stderr_lines};

/// Runs `hermite bench ARGS --json` and parses its lines.
fn bench(args: &[&str]) -> Vec<Value> {
    let mut all = vec!["bench", "--json", "--runs", "1"];
    all.extend_from_slice(args);
    let out = hermite(&all, &[]);
    assert_success(&out, "hermite bench");
    String::from_utf8(out.stdout)
        .expect("UTF-8")
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{e}: {l}")))
        .collect()
}

fn number(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} missing or not a number in {v}"))
}

#[test]
fn json_has_every_phase_and_ceiling() {
    let gpu = common::gpu().is_some();
    let args = [
        "--splines",
        "300",
        "--points",
        "9",
        "--samples",
        "5",
        "--dim",
        "3",
    ];
    let mut args = args.to_vec();
    if !gpu {
        args.extend_from_slice(&["--backend", "cpu"]);
    }
    let figures = bench(&args);
    assert_eq!(figures.len(), if gpu { 2 } else { 1 }, "{figures:?}");
    for f in &figures {
        // 300 splines × (8 segments × 5 + 1) samples, 3 f32 each.
        assert_eq!(number(f, "samples"), 300.0 * 41.0, "{f}");
        assert_eq!(number(f, "output_bytes"), 300.0 * 41.0 * 12.0, "{f}");
        for key in [
            "solve_s",
            "solve_fresh_memory_s",
            "cpu_store_ceiling_samples_per_s",
            "kernel_s",
            "kernel_samples_per_s",
            "end_to_end_s",
            "end_to_end_samples_per_s",
            "end_to_end_gb_per_s",
            "kernel_fraction_of_ceiling",
            "end_to_end_fraction_of_ceiling",
        ] {
            let v = number(f, key);
            assert!(v.is_finite() && v > 0.0, "{key} = {v} in {f}");
        }
    }
    for f in &figures {
        // Where the figures come from: the build and the host (lavapipe's speed is its CPU's).
        assert_eq!(f["hermite_version"], env!("CARGO_PKG_VERSION"), "{f}");
        assert!(
            f["host"]["cpu"].as_str().is_some_and(|c| !c.is_empty()),
            "{f}"
        );
        assert!(f["host"]["cores"].as_u64().is_some_and(|c| c >= 1), "{f}");
        assert_eq!(number(f, "runs"), 1.0);
        for key in [
            "kernel_fraction_of_ceiling_spread",
            "end_to_end_fraction_of_ceiling_spread",
        ] {
            assert_eq!(number(f, key), 0.0, "one run has no spread: {f}");
        }
    }
    let cpu = figures.iter().find(|f| f["backend"] == "cpu").expect("cpu");
    assert!(number(cpu, "fresh_memory_samples_per_s") > 0.0);
    if let Some(g) = figures.iter().find(|f| f["backend"] == "gpu") {
        for key in [
            "gpu_store_ceiling_samples_per_s",
            "upload_s",
            "pack_s",
            "readback_s",
            "chunk_bytes",
        ] {
            let v = number(g, key);
            assert!(v.is_finite() && v > 0.0, "{key} = {v} in {g}");
        }
        // The phases are parts of the end-to-end run they were measured in: packing is part
        // of the upload, and upload, waiting and readback happen one after another.
        let phases = number(g, "upload_s") + number(g, "wait_s") + number(g, "readback_s");
        assert!(number(g, "pack_s") <= number(g, "upload_s"), "{g}");
        assert!(
            phases <= number(g, "end_to_end_s"),
            "phases {phases} s in {g}"
        );
        assert_eq!(number(g, "chunks"), 1.0, "a 148 KB batch is one chunk: {g}");
        // The adapter with its driver, and the kernel on the device's clock where the
        // device keeps one (lavapipe does), else nulls.
        let gpu = common::gpu().expect("a GPU");
        assert_eq!(g["adapter"]["name"], gpu.info().name.as_str());
        assert_eq!(g["adapter"]["driver"], gpu.info().driver.as_str());
        let timed = g["timestamps"].as_bool().expect("timestamps");
        assert_eq!(timed, gpu.timestamps());
        for key in [
            "device_kernel_s",
            "device_kernel_samples_per_s",
            "device_store_ceiling_s",
            "device_kernel_fraction_of_ceiling",
        ] {
            if timed {
                let v = number(g, key);
                assert!(v.is_finite() && v > 0.0, "{key} = {v} in {g}");
            } else {
                assert!(g[key].is_null(), "{key} in {g}");
            }
        }
        if timed {
            // The pass on the device lies inside the host's submit-to-done.
            assert!(
                number(g, "device_kernel_s") <= number(g, "kernel_s") * 1.05,
                "{g}"
            );
        }
    }
}

#[test]
fn chunk_mib_cuts_the_gpu_batch() {
    if common::gpu().is_none() {
        return;
    }
    // 2 000 splines × (15 × 64 + 1) samples × 8 bytes = 15.4 MB: 15 chunks of 1 MiB.
    let args = [
        "--backend",
        "gpu",
        "--splines",
        "2000",
        "--samples",
        "64",
        "--chunk-mib",
        "1",
    ];
    let figures = bench(&args);
    let g = &figures[0];
    assert_eq!(g["backend"], "gpu");
    assert!(number(g, "chunks") >= 15.0, "{g}");
    assert!(number(g, "chunk_bytes") <= f64::from(1u32 << 20), "{g}");
}

#[test]
fn bad_options_get_one_line_and_exit_2() {
    for args in [
        &["bench", "--points", "1"][..],
        &["bench", "--samples", "0"],
        &["bench", "--splines", "0"],
        &["bench", "--dim", "5", "--backend", "cpu"],
        &["bench", "--dim", "0", "--sweep"],
    ] {
        let out = hermite(args, &[]);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let lines = stderr_lines(&out);
        assert_eq!(lines.len(), 1, "{args:?}: {lines:?}");
        assert!(lines[0].starts_with("hermite: "), "{args:?}: {lines:?}");
    }
}

/// `bench --render` on a tiny batch: one JSON object with every frame's time (the resident
/// frame by both rasterisers), the ratios, and pictures with about as much ink as
/// tiny-skia's.
#[test]
fn render_bench_reports_each_path() {
    if common::gpu().is_none() {
        return;
    }
    let args = [
        "--render",
        "--splines",
        "20",
        "--points",
        "5",
        "--samples",
        "4",
        "--size",
        "96x64",
    ];
    let figures = bench(&args);
    assert_eq!(figures.len(), 1, "{figures:?}");
    let f = &figures[0];
    assert_eq!(number(f, "samples"), 20.0 * 17.0, "{f}");
    assert_eq!((number(f, "width"), number(f, "height")), (96.0, 64.0));
    for key in [
        "render_end_to_end_s",
        "resident_frame_s",
        "upload_frame_s",
        "tiny_skia_s",
        "upload_over_resident",
        "resident_samples_s",
        "upload_samples_s",
        "upload_samples_over_resident_samples",
        "tiny_skia_over_resident",
        "tiny_skia_over_render_end_to_end",
        "render_samples",
        "resident_frame_other_raster_s",
        "other_raster_over_resident",
        "cover",
    ] {
        let v = number(f, key);
        assert!(v.is_finite() && v > 0.0, "{key} = {v} in {f}");
    }
    assert!(
        f["host"]["cpu"].is_string() && f["adapter"]["name"].is_string(),
        "{f}"
    );
    // A sparse picture: triangles chosen, tiles timed beside them.
    assert_eq!(f["raster"], "triangles", "{f}");
    for ink in f["ink_relative_to_tiny_skia"].as_array().unwrap() {
        let ink = ink.as_f64().unwrap();
        assert!((0.8..1.25).contains(&ink), "ink {ink} in {f}");
    }
}

/// `bench --tolerance`: per backend its own sample count, its points per segment against
/// the uniform bound's, where it placed its samples, and its rate against the same
/// backend at `--samples` in the same runs (the ratio the tolerance path is held to).
#[test]
fn tolerance_bench_reports_against_the_uniform_path() {
    let gpu = common::gpu().is_some();
    let mut args = vec![
        "--tolerance",
        "1e-3",
        "--splines",
        "200",
        "--points",
        "7",
        "--samples",
        "6",
    ];
    if !gpu {
        args.extend_from_slice(&["--backend", "cpu"]);
    }
    let figures = bench(&args);
    assert_eq!(figures.len(), if gpu { 2 } else { 1 }, "{figures:?}");
    for f in &figures {
        let per = number(f, "points_per_segment");
        let bound = number(f, "uniform_bound_points_per_segment");
        assert!(
            (1.0..=bound).contains(&per),
            "{per} against the bound's {bound}: {f}"
        );
        // 200 splines × 6 segments, a spline's final knot besides.
        let samples = number(f, "samples");
        assert_eq!(samples, (per * 1200.0 + 200.0).round(), "{f}");
        assert_eq!(number(f, "uniform_samples_per_segment"), 6.0, "{f}");
        for key in [
            "end_to_end_s",
            "end_to_end_points_per_s",
            "uniform_end_to_end_samples_per_s",
            "fraction_of_uniform",
        ] {
            let v = number(f, key);
            assert!(v.is_finite() && v > 0.0, "{key} = {v} in {f}");
        }
        let rate = number(f, "end_to_end_points_per_s");
        let ratio = rate / number(f, "uniform_end_to_end_samples_per_s");
        assert!(
            (ratio / number(f, "fraction_of_uniform") - 1.0).abs() < 1e-9,
            "{f}"
        );
        match f["backend"].as_str() {
            Some("cpu") => assert!(number(f, "place_s") > 0.0, "{f}"),
            Some("gpu") => assert!(f["place_s"].is_null(), "placed on the device: {f}"),
            other => panic!("backend {other:?} in {f}"),
        }
    }
}
