//! `hermite eval --precision f64 --backend cpu` through the binary, in every format: the
//! f64 reference agrees with SciPy to 1e-12 on the fixtures' cases (their first evaluation
//! points are exactly `--samples 5`'s), CSV and JSON digits read back to the NPY's exact
//! f64 values, and the GPU refuses with a one-line error.

mod common;

use std::path::Path;

use serde_json::Value;

use common::{assert_success, hermite, read_npy, stderr_lines};

const TOLERANCE: f64 = 1e-12;

/// The fixture's cases of dimension `dim`, from both fixture files.
fn cases(dim: usize) -> Vec<Value> {
    let mut all = Vec::new();
    for name in ["scipy.json", "scipy_rules.json"] {
        let path = format!("{}/fixtures/{name}", env!("CARGO_MANIFEST_DIR"));
        let fixture: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        all.extend(
            fixture["cases"]
                .as_array()
                .unwrap()
                .iter()
                .filter(|c| c["spline"]["points"][0].as_array().unwrap().len() == dim)
                .cloned(),
        );
    }
    all
}

fn rows(v: &Value) -> Vec<Vec<f64>> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|r| {
            r.as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        })
        .collect()
}

/// Positions, first and second derivatives per spline, as the binary wrote them.
type Written = Vec<[Vec<f64>; 3]>;

fn read_csv(path: &Path, dim: usize, splines: usize) -> Written {
    let text = std::fs::read_to_string(path).unwrap();
    let mut out: Written = (0..splines).map(|_| Default::default()).collect();
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let s: usize = f[0].parse().unwrap();
        for (k, array) in out[s].iter_mut().enumerate() {
            let at = 3 + k * dim;
            array.extend(f[at..at + dim].iter().map(|v| v.parse::<f64>().unwrap()));
        }
    }
    out
}

fn read_json(path: &Path) -> Written {
    let v = common::parse_json_output(path);
    v["splines"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| {
            ["points", "derivatives", "second_derivatives"]
                .map(|k| rows(&s[k]).into_iter().flatten().collect())
        })
        .collect()
}

fn read_npy_f64(path: &Path, dim: usize) -> Written {
    let f64s = |p: &Path| {
        let (descr, shape, data) = read_npy(p);
        assert_eq!(descr, "<f8", "{}", p.display());
        assert_eq!(shape.len(), 2);
        assert_eq!(shape[1], dim);
        data.chunks_exact(8)
            .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
            .collect::<Vec<f64>>()
    };
    let stem = path.with_extension("");
    let arrays = [
        f64s(path),
        f64s(&stem.with_extension("derivatives.npy")),
        f64s(&stem.with_extension("second_derivatives.npy")),
    ];
    let (_, _, data) = read_npy(&stem.with_extension("offsets.npy"));
    let mut offsets: Vec<usize> = data
        .chunks_exact(8)
        .map(|b| u64::from_le_bytes(b.try_into().unwrap()) as usize)
        .collect();
    offsets.push(arrays[0].len() / dim);
    offsets
        .windows(2)
        .map(|w| arrays.clone().map(|a| a[w[0] * dim..w[1] * dim].to_vec()))
        .collect()
}

/// Compares one spline's output with its SciPy case; returns the mismatches.
fn against_scipy(case: &Value, got: &[Vec<f64>; 3], dim: usize) -> Vec<String> {
    let x: Vec<f64> = case["x"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let count = (x.len() - 1) * 5 + 1;
    let want = [&case["values"], &case["d1"], &case["d2"]].map(|v| {
        rows(v)
            .into_iter()
            .take(count)
            .flatten()
            .collect::<Vec<f64>>()
    });
    let largest = |v: &[f64]| v.iter().fold(1e-300f64, |m, x| m.max(x.abs()));
    let h_min = x
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(f64::INFINITY, f64::min);
    // As tests/scipy.rs: a derivative that vanishes in exact arithmetic is judged against
    // the data's natural size for it, and a second derivative in a short segment against
    // the slopes over its gap.
    let values = largest(&want[0]);
    let natural = |scale: f64, n: f64| if scale <= 1e-9 * n { n } else { scale };
    let d1 = natural(largest(&want[1]), values / h_min);
    let d2 = natural(largest(&want[2]), values / (h_min * h_min));
    let mut bad = Vec::new();
    for (k, (g, w)) in got.iter().zip(&want).enumerate() {
        if g.len() != w.len() {
            bad.push(format!("array {k}: {} values, want {}", g.len(), w.len()));
            continue;
        }
        for (i, (g, w)) in g.iter().zip(w).enumerate() {
            let segment = (i / dim / 5).min(x.len() - 2);
            let scale = [values, d1, d2.max(d1 / (x[segment + 1] - x[segment]))][k];
            if (g - w).abs() > TOLERANCE * scale {
                bad.push(format!("array {k}, value {i}: {g:e} vs SciPy's {w:e}"));
            }
        }
    }
    bad
}

#[test]
fn f64_output_agrees_with_scipy_in_every_format() {
    let dir = common::temp_dir();
    for dim in 1..=4 {
        let cases = cases(dim);
        let splines: Vec<Value> = cases.iter().map(|c| c["spline"].clone()).collect();
        let input = dir.path().join(format!("in{dim}.json"));
        std::fs::write(
            &input,
            serde_json::json!({ "splines": splines }).to_string(),
        )
        .unwrap();
        let mut outputs = Vec::new();
        for format in ["csv", "json", "npy"] {
            let out = dir.path().join(format!("out{dim}.{format}"));
            let args = [
                "eval",
                input.to_str().unwrap(),
                "-o",
                out.to_str().unwrap(),
                "--precision",
                "f64",
                "--backend",
                "cpu",
                "--samples",
                "5",
                "--derivatives",
                "2",
            ];
            assert_success(&hermite(&args, &[]), "eval --precision f64");
            let written = match format {
                "csv" => read_csv(&out, dim, cases.len()),
                "json" => read_json(&out),
                _ => read_npy_f64(&out, dim),
            };
            assert_eq!(written.len(), cases.len());
            let bad: Vec<String> = cases
                .iter()
                .zip(&written)
                .flat_map(|(c, w)| {
                    against_scipy(c, w, dim)
                        .into_iter()
                        .map(move |b| format!("{}: {b}", c["name"]))
                })
                .collect();
            assert!(
                bad.is_empty(),
                "{format}, dim {dim}: {} mismatches, first {:?}",
                bad.len(),
                &bad[..bad.len().min(5)]
            );
            outputs.push(written);
        }
        // Round-trip digits: the text formats read back to the NPY's exact values.
        assert!(
            outputs[0] == outputs[2],
            "CSV digits do not round-trip, dim {dim}"
        );
        assert!(
            outputs[1] == outputs[2],
            "JSON digits do not round-trip, dim {dim}"
        );
    }
}

/// With `--at` and `--tolerance` the f64 output is `Curves::eval` at the parameters written
/// beside it (`OUT.t.npy`), derivatives included, to the last bits.
#[test]
fn f64_output_at_given_and_placed_parameters() {
    let dir = common::temp_dir();
    let input = dir.path().join("in.json");
    let batch = common::random::mixed(2, 24, 9);
    let curves = common::write_input(&input, &batch, common::mixed_knots);
    let text = std::fs::read_to_string(&input).unwrap();
    let curves = {
        let read = hermite::io::json::parse(&text, &hermite::io::Defaults::default()).unwrap();
        assert_eq!(read.len(), curves.len());
        hermite::solve(read)
    };
    let lists: Vec<Vec<f64>> = (0..curves.len())
        .map(|s| {
            let x = curves.knots(s);
            (0..9)
                .map(|i| x[0] + (x[x.len() - 1] - x[0]) * (f64::from(i) / 8.0 * 1.2 - 0.1))
                .collect()
        })
        .collect();
    let params = dir.path().join("at.json");
    std::fs::write(&params, serde_json::json!({ "at": lists }).to_string()).unwrap();
    for sampling in [["--at", params.to_str().unwrap()], ["--tolerance", "0.01"]] {
        let out = dir.path().join("out.npy");
        let mut args = vec![
            "eval",
            input.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--precision",
            "f64",
            "--backend",
            "cpu",
            "--derivatives",
            "2",
        ];
        args.extend(sampling);
        assert_success(&hermite(&args, &[]), &format!("{sampling:?}"));
        let written = read_npy_f64(&out, 2);
        let (_, _, t) = read_npy(&dir.path().join("out.t.npy"));
        let t: Vec<f64> = t
            .chunks_exact(8)
            .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
            .collect();
        let mut at = 0;
        for (s, [p, d1, d2]) in written.iter().enumerate() {
            let x = curves.knots(s);
            for i in 0..p.len() / 2 {
                let e = curves.eval(s, t[at]);
                let scale = curves.points(s).iter().fold(1.0f64, |m, v| m.max(v.abs()))
                    / (x[1] - x[0]).min(1.0).powi(2);
                for c in 0..2 {
                    for (got, want) in [
                        (p[2 * i + c], e.value[c]),
                        (d1[2 * i + c], e.d1[c]),
                        (d2[2 * i + c], e.d2[c]),
                    ] {
                        assert!(
                            (got - want).abs() <= 1e-12 * scale,
                            "{sampling:?} spline {s} t {}: {got} vs {want}",
                            t[at]
                        );
                    }
                }
                at += 1;
            }
        }
        assert_eq!(at, t.len(), "{sampling:?}: one parameter a sample");
    }
}

#[test]
fn f64_from_the_gpu_is_refused_with_one_line() {
    let dir = common::temp_dir();
    let input = dir.path().join("in.json");
    std::fs::write(&input, r#"{"splines":[{"points":[[0,0],[1,1],[2,0]]}]}"#).unwrap();
    let out = dir.path().join("out.csv");
    let args = [
        "eval",
        input.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--precision",
        "f64",
        "--backend",
        "gpu",
    ];
    let o = hermite(&args, &[]);
    assert_eq!(o.status.code(), Some(2));
    let lines = stderr_lines(&o);
    assert_eq!(lines.len(), 1, "{lines:?}");
    assert!(lines[0].contains("--backend cpu"), "{lines:?}");
    assert!(!out.exists(), "nothing written");
}
