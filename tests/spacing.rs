//! `hermite eval --spacing D` and `hermite lengths` through the binary: samples D apart
//! along the curve (to 1e-9 D in f64 on the CPU, 1e-5 D in f32 on the CPU and the GPU), the
//! last gap at most D, every spline from its first knot to its last; lengths in every
//! format; bad spacings refused in one line before anything is written.

mod common;

use std::path::Path;

use common::{assert_success, hermite, mixed_knots, random, stderr_lines, temp_dir, write_input};
use hermite::Curves;
use hermite::testing::check::arc;

/// Runs `eval --spacing` into JSON and checks the gaps to `tolerance` of D, and the points
/// against the f64 curve to `points` relative to each spline's size.
fn check_spacing(
    dir: &Path,
    curves: &Curves,
    input: &str,
    args: &[&str],
    spacing: f64,
    tolerance: f64,
    points: f64,
) {
    let out = dir.join(format!("out-{}.json", args.join("")));
    let d = spacing.to_string();
    let mut all = vec![
        "eval",
        input,
        "--spacing",
        &d,
        "-o",
        out.to_str().unwrap(),
        "--quiet",
    ];
    all.extend(args);
    let run = hermite(&all, &[]);
    assert_success(&run, &format!("{args:?}"));
    let v = common::parse_json_output(&out);
    let splines = v["splines"].as_array().expect("splines");
    assert_eq!(splines.len(), curves.len());
    for (s, spline) in splines.iter().enumerate() {
        let t: Vec<f64> = spline["t"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let x = curves.knots(s);
        assert!(t.len() >= 2, "{args:?} spline {s}: {} samples", t.len());
        assert_eq!(t[0], x[0], "{args:?} spline {s} starts at its first knot");
        assert_eq!(
            t[t.len() - 1],
            x[x.len() - 1],
            "{args:?} spline {s} ends at its last knot"
        );
        let n = t.len() - 1;
        for i in 0..n {
            let gap = arc(curves, s, t[i], t[i + 1]);
            if i + 1 < n {
                assert!(
                    (gap - spacing).abs() <= tolerance * spacing,
                    "{args:?} spline {s} gap {i}: {gap} for D = {spacing}"
                );
            } else {
                assert!(
                    gap > 0.0 || n == 1,
                    "{args:?} spline {s}: an empty last gap"
                );
                assert!(
                    gap <= spacing * (1.0 + tolerance),
                    "{args:?} spline {s}: last gap {gap} > D = {spacing}"
                );
            }
        }
        let size = curves
            .points(s)
            .iter()
            .fold(1e-300_f64, |m, v| m.max(v.abs()));
        for (i, p) in spline["points"].as_array().unwrap().iter().enumerate() {
            let want = curves.eval(s, t[i]).value;
            for (c, v) in p.as_array().unwrap().iter().enumerate() {
                let got = v.as_f64().unwrap();
                assert!(
                    (got - want[c]).abs() <= points * size,
                    "{args:?} spline {s} sample {i}: {got} vs {}",
                    want[c]
                );
            }
        }
    }
}

/// Unit-sized splines of every end condition and knot spacing, in 2 and 3 dimensions.
fn batches(dir: &Path) -> Vec<(String, Curves, f64)> {
    [2, 3]
        .into_iter()
        .map(|dim| {
            let path = dir.join(format!("in{dim}.json"));
            let curves = write_input(
                &path,
                &random::mixed_unit(dim, 24, 40 + dim as u64),
                mixed_knots,
            );
            let shortest = curves.lengths().into_iter().fold(f64::INFINITY, f64::min);
            // Several samples on the shortest spline, hundreds on the longest.
            (path.to_str().unwrap().to_owned(), curves, shortest / 3.7)
        })
        .collect()
}

#[test]
fn spacing_on_the_cpu_in_f64_and_f32() {
    let dir = temp_dir();
    for (input, curves, d) in batches(dir.path()) {
        check_spacing(
            dir.path(),
            &curves,
            &input,
            &["--backend", "cpu", "--precision", "f64"],
            d,
            1e-9,
            1e-13,
        );
        check_spacing(
            dir.path(),
            &curves,
            &input,
            &["--backend", "cpu"],
            d,
            1e-5,
            1e-5,
        );
    }
}

#[test]
fn spacing_on_the_gpu() {
    if common::gpu().is_none() {
        return; // skipped loudly (a failure under HERMITE_REQUIRE_GPU=1)
    }
    let dir = temp_dir();
    for (input, curves, d) in batches(dir.path()) {
        check_spacing(
            dir.path(),
            &curves,
            &input,
            &["--backend", "gpu"],
            d,
            1e-5,
            1e-5,
        );
    }
}

/// `--spacing` gives `t` as `--at` does in every format: NPY OUT.t.npy (float64) beside the
/// samples, CSV's t column.
#[test]
fn spacing_writes_t_in_npy_and_csv() {
    let dir = temp_dir();
    let (input, curves, d) = batches(dir.path()).remove(0);
    let npy = dir.path().join("o.npy");
    let d = d.to_string();
    assert_success(
        &hermite(
            &[
                "eval",
                &input,
                "--spacing",
                &d,
                "--backend",
                "cpu",
                "-o",
                npy.to_str().unwrap(),
            ],
            &[],
        ),
        "npy",
    );
    let (descr, shape, data) = common::read_npy(&dir.path().join("o.t.npy"));
    assert_eq!(descr, "<f8");
    let t: Vec<f64> = data
        .chunks_exact(8)
        .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
        .collect();
    assert_eq!(shape, [t.len()]);
    let (_, offsets, _) = common::read_npy(&dir.path().join("o.offsets.npy"));
    assert_eq!(offsets, [curves.len()]);
    let csv = hermite(&["eval", &input, "--spacing", &d, "--backend", "cpu"], &[]);
    assert_success(&csv, "csv");
    let text = String::from_utf8(csv.stdout).unwrap();
    let column: Vec<f64> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(2).unwrap().parse().unwrap())
        .collect();
    assert_eq!(column, t);
}

#[test]
fn bad_spacings_fail_in_one_line_and_write_nothing() {
    let dir = temp_dir();
    let (input, _, _) = batches(dir.path()).remove(0);
    let out = dir.path().join("bad.json");
    let o = out.to_str().unwrap();
    let cases: [(&[&str], &str); 8] = [
        (
            &["--spacing", "0"],
            "--spacing must be positive and finite, not 0",
        ),
        (
            &["--spacing", "-1"],
            "--spacing must be positive and finite, not -1",
        ),
        (
            &["--spacing", "nan"],
            "--spacing must be positive and finite, not NaN",
        ),
        (
            &["--spacing", "inf"],
            "--spacing must be positive and finite, not inf",
        ),
        (
            &["--spacing", "1e-300"],
            "output too large: --spacing 1e-300",
        ),
        (&["--spacing", "1", "--samples", "4"], "exclude each other"),
        (
            &["--spacing", "1", "--extrapolate", "clamp"],
            "--extrapolate applies to --at only",
        ),
        (&["--spacing", "1", "--format", "svg"], "--spacing"),
    ];
    for (args, message) in cases {
        let mut all = vec!["eval", &input, "-o", o, "--backend", "cpu"];
        all.extend(args);
        let run = hermite(&all, &[]);
        assert_eq!(run.status.code(), Some(2), "{args:?}");
        let lines = stderr_lines(&run);
        assert_eq!(lines.len(), 1, "{args:?}: {lines:?}");
        assert!(lines[0].contains(message), "{args:?}: {lines:?}");
        assert!(!out.exists(), "{args:?} wrote {o}");
    }
}

#[test]
fn lengths_in_every_format() {
    let dir = temp_dir();
    let (input, curves, _) = batches(dir.path()).remove(0);
    let want = curves.lengths();
    let json = dir.path().join("l.json");
    assert_success(
        &hermite(&["lengths", &input, "-o", json.to_str().unwrap()], &[]),
        "json",
    );
    let v = common::parse_json_output(&json);
    let got: Vec<f64> = v["lengths"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(got, want);
    let npy = dir.path().join("l.npy");
    assert_success(
        &hermite(&["lengths", &input, "-o", npy.to_str().unwrap()], &[]),
        "npy",
    );
    let (descr, shape, data) = common::read_npy(&npy);
    assert_eq!((descr.as_str(), shape), ("<f8", vec![want.len()]));
    let got: Vec<f64> = data
        .chunks_exact(8)
        .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
        .collect();
    assert_eq!(got, want);
    let csv = hermite(&["lengths", &input], &[]);
    assert_success(&csv, "csv");
    let text = String::from_utf8(csv.stdout).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("spline,length"));
    let got: Vec<f64> = lines
        .enumerate()
        .map(|(s, l)| {
            let (a, b) = l.split_once(',').unwrap();
            assert_eq!(a.parse::<usize>().unwrap(), s);
            b.parse().unwrap()
        })
        .collect();
    assert_eq!(got, want);
    // An output that is the input is refused, and the input kept.
    let before = std::fs::read(&input).unwrap();
    let run = hermite(&["lengths", &input, "-o", &input], &[]);
    assert_eq!(run.status.code(), Some(2));
    assert!(stderr_lines(&run)[0].contains("this output is the input"));
    assert_eq!(std::fs::read(&input).unwrap(), before);
}

/// `check --spacing D` through the binary: every dim's batch placed on the CPU and
/// evaluated on the device, its gaps within 1e-9 D (f64) and 1e-5 D (the device's samples),
/// the last at most D, in the JSON report and in the prose; a bad D refused in one line.
#[test]
fn check_spacing_reports_the_gaps() {
    if common::gpu().is_none() {
        return; // skipped loudly (a failure under HERMITE_REQUIRE_GPU=1)
    }
    let run = hermite(
        &["check", "--json", "--splines", "120", "--spacing", "0.5"],
        &[],
    );
    assert_success(&run, "check --spacing --json");
    let text = String::from_utf8(run.stdout).unwrap();
    let report: serde_json::Value = serde_json::from_str(text.trim()).expect("one JSON object");
    let s = &report["spacing"];
    let number = |key: &str| {
        s[key]
            .as_f64()
            .unwrap_or_else(|| panic!("{key} missing in {s}"))
    };
    assert_eq!(number("spacing"), 0.5);
    assert!(number("samples") > 240.0, "{s}");
    assert!(number("cpu_gap_error") <= 1e-9, "{s}");
    assert!(number("device_gap_error") <= 1e-5, "{s}");
    let last = number("largest_last_gap");
    assert!(last > 0.0 && last <= 1.0 + 1e-9, "{s}");
    assert_eq!(s["within"], true, "{s}");
    assert_eq!(report["passed"], true, "{report}");
    let spaced = report["sampling"]
        .as_array()
        .unwrap()
        .iter()
        .find(|m| m["sampling"] == "spacing")
        .unwrap_or_else(|| panic!("no spacing in {}", report["sampling"]));
    assert_eq!(spaced["samples"], s["samples"]);
    assert_eq!(spaced["outside"], 0);

    let run = hermite(&["check", "--splines", "40", "--spacing", "0.5"], &[]);
    assert_success(&run, "check --spacing");
    let text = String::from_utf8(run.stdout).unwrap();
    for dim in 1..=4 {
        assert!(
            text.lines()
                .any(|l| l.starts_with(&format!("dim {dim}, spacing 5e-1: "))
                    && l.contains(" D on the device")),
            "{text}"
        );
    }
    assert!(text.contains("check passed"), "{text}");

    let run = hermite(&["check", "--spacing", "0"], &[]);
    assert_eq!(run.status.code(), Some(2));
    let lines = stderr_lines(&run);
    assert_eq!(lines.len(), 1, "{lines:?}");
    assert!(
        lines[0].contains("--spacing must be positive and finite, not 0"),
        "{lines:?}"
    );
}

/// `bench --spacing D` on a small batch: per backend one JSON object with the samples
/// `eval --spacing D` would write (counted here from the lengths), where they were placed,
/// and the rate against the same backend at `--samples` in the same runs. (Speed itself is
/// never asserted.)
#[test]
fn bench_spacing_reports_against_the_uniform_path() {
    let gpu = common::gpu().is_some();
    let mut args = vec![
        "bench",
        "--json",
        "--runs",
        "1",
        "--spacing",
        "0.25",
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
    let run = hermite(&args, &[]);
    assert_success(&run, "bench --spacing");
    let figures: Vec<serde_json::Value> = String::from_utf8(run.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{e}: {l}")))
        .collect();
    assert_eq!(figures.len(), if gpu { 2 } else { 1 }, "{figures:?}");
    // The bench's batch, and the samples --spacing places on it: the start, each step
    // short of the length (by more than 1e-9 D), the end.
    let d = 0.25;
    let curves = hermite::solve(random::uniform(2, 200, 7, 1));
    let want: f64 = curves
        .lengths()
        .iter()
        .map(|&l| 2.0 + (1..).take_while(|&j| l - j as f64 * d > 1e-9 * d).count() as f64)
        .sum();
    let number = |f: &serde_json::Value, key: &str| {
        f[key]
            .as_f64()
            .unwrap_or_else(|| panic!("{key} missing or not a number in {f}"))
    };
    for f in &figures {
        assert_eq!(number(f, "samples"), want, "{f}");
        assert_eq!(number(f, "spacing"), d, "{f}");
        assert_eq!(number(f, "samples_per_spline"), want / 200.0, "{f}");
        assert_eq!(number(f, "uniform_samples_per_segment"), 6.0, "{f}");
        for key in [
            "place_s",
            "end_to_end_s",
            "end_to_end_samples_per_s",
            "cpu_store_ceiling_samples_per_s",
            "uniform_end_to_end_samples_per_s",
            "fraction_of_uniform",
        ] {
            let v = number(f, key);
            assert!(v.is_finite() && v > 0.0, "{key} = {v} in {f}");
        }
        let ratio =
            number(f, "end_to_end_samples_per_s") / number(f, "uniform_end_to_end_samples_per_s");
        assert!(
            (ratio / number(f, "fraction_of_uniform") - 1.0).abs() < 1e-9,
            "{f}"
        );
        assert!(
            ["cpu", "gpu"].contains(&f["backend"].as_str().unwrap()),
            "{f}"
        );
    }
    let run = hermite(&["bench", "--spacing", "-1", "--backend", "cpu"], &[]);
    assert_eq!(run.status.code(), Some(2));
    let lines = stderr_lines(&run);
    assert_eq!(lines.len(), 1, "{lines:?}");
    assert!(
        lines[0].contains("--spacing must be positive and finite"),
        "{lines:?}"
    );
}
