//! NPY input through the command (DESIGN §3, "Input"): `IN.npy` with `IN.offsets.npy`
//! gives exactly the output of the same splines given as JSON, and bad NPY input fails
//! with one line naming the file or the spline, exit status 2 and no output file.

use std::path::Path;
use std::process::{Command, Output};

const HERMITE: &str = env!("CARGO_BIN_EXE_hermite");

/// Runs `hermite eval INPUT -o OUT --backend cpu --samples 4 ARGS...` in `dir`.
fn eval(dir: &Path, input: &str, out: &str, args: &[&str]) -> Output {
    std::fs::create_dir_all("/tmp/xdg").unwrap();
    Command::new(HERMITE)
        .current_dir(dir)
        .env("XDG_RUNTIME_DIR", "/tmp/xdg")
        .args([
            "eval",
            input,
            "-o",
            out,
            "--backend",
            "cpu",
            "--samples",
            "4",
        ])
        .args(args)
        .output()
        .expect("hermite runs")
}

/// An `.npy` file, version 1.0, built by hand: magic, version, header length, the dict
/// padded with spaces and ended by a newline to a multiple of 64 bytes, then `data`.
fn npy(descr: &str, shape: &[usize], data: &[u8]) -> Vec<u8> {
    let dims: Vec<String> = shape.iter().map(usize::to_string).collect();
    let shape = match dims.len() {
        1 => format!("({},)", dims[0]),
        _ => format!("({})", dims.join(", ")),
    };
    let mut dict = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}");
    while !(10 + dict.len() + 1).is_multiple_of(64) {
        dict.push(' ');
    }
    dict.push('\n');
    let mut v = b"\x93NUMPY\x01\x00".to_vec();
    v.extend_from_slice(&(dict.len() as u16).to_le_bytes());
    v.extend_from_slice(dict.as_bytes());
    v.extend_from_slice(data);
    v
}

fn f8(values: &[f64]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

fn f4(values: &[f64]) -> Vec<u8> {
    values
        .iter()
        .flat_map(|&v| (v as f32).to_le_bytes())
        .collect()
}

fn u8s(values: &[u64]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

fn i8s(values: &[i64]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

/// The files in `dir`, sorted.
fn listing(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// The same splines as JSON, without `end` or `knots` (the command's defaults apply).
fn json(splines: &[Vec<Vec<f64>>]) -> String {
    let splines: Vec<String> = splines
        .iter()
        .map(|points| {
            let points: Vec<String> = points
                .iter()
                .map(|p| {
                    let c: Vec<String> = p.iter().map(|v| format!("{v:?}")).collect();
                    format!("[{}]", c.join(","))
                })
                .collect();
            format!("{{\"points\":[{}]}}", points.join(","))
        })
        .collect();
    format!("{{\"splines\":[{}]}}", splines.join(","))
}

/// Evaluates `splines` (every value exact in f32) from NPY (`descr`, with 1-D points when
/// `flat`, offsets of `offsets_descr`) and from JSON, and compares the CSV bytes.
fn same_as_json(splines: &[Vec<Vec<f64>>], descr: &str, flat: bool, offsets_descr: &str) {
    let args = ["--end", "not-a-knot", "--knots", "chordal"];
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let dim = splines[0][0].len();
    let values: Vec<f64> = splines.iter().flatten().flatten().copied().collect();
    let data = if descr == "<f8" {
        f8(&values)
    } else {
        f4(&values)
    };
    let points = values.len() / dim;
    let shape: &[usize] = if flat { &[points] } else { &[points, dim] };
    std::fs::write(d.join("in.npy"), npy(descr, shape, &data)).unwrap();
    let mut starts = Vec::new();
    let mut at = 0;
    for s in splines {
        starts.push(at);
        at += s.len();
    }
    let offsets = if offsets_descr == "<u8" {
        u8s(&starts.iter().map(|&o| o as u64).collect::<Vec<_>>())
    } else {
        i8s(&starts.iter().map(|&o| o as i64).collect::<Vec<_>>())
    };
    std::fs::write(
        d.join("in.offsets.npy"),
        npy(offsets_descr, &[starts.len()], &offsets),
    )
    .unwrap();
    std::fs::write(d.join("in.json"), json(splines)).unwrap();
    for (input, out) in [("in.npy", "npy.csv"), ("in.json", "json.csv")] {
        let o = eval(d, input, out, &args);
        assert!(
            o.status.success(),
            "{input}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    }
    let from_npy = std::fs::read(d.join("npy.csv")).unwrap();
    let from_json = std::fs::read(d.join("json.csv")).unwrap();
    assert!(
        from_npy.len() > 100,
        "{}",
        String::from_utf8_lossy(&from_npy)
    );
    assert!(
        from_npy == from_json,
        "NPY ({descr}, offsets {offsets_descr}) and JSON outputs differ:\n{}\n---\n{}",
        String::from_utf8_lossy(&from_npy),
        String::from_utf8_lossy(&from_json)
    );
}

fn plane() -> Vec<Vec<Vec<f64>>> {
    vec![
        vec![
            vec![0.0, 0.0],
            vec![1.0, 2.0],
            vec![3.0, 3.0],
            vec![6.0, 3.0],
            vec![8.0, 0.0],
        ],
        vec![vec![0.0, 0.0], vec![1.0, 1.0]],
        vec![vec![0.5, -1.0], vec![2.0, 0.25], vec![4.0, 4.0]],
    ]
}

#[test]
fn float64_points_give_the_json_output() {
    same_as_json(&plane(), "<f8", false, "<u8");
}

#[test]
fn float32_points_and_signed_offsets_give_the_json_output() {
    same_as_json(&plane(), "<f4", false, "<i8");
}

#[test]
fn one_dimensional_points_give_the_json_output() {
    let line = |v: &[f64]| v.iter().map(|&x| vec![x]).collect::<Vec<_>>();
    let splines = [
        line(&[0.0, 1.0, 3.0, 6.0, 8.0]),
        line(&[2.0, 5.0]),
        line(&[-1.0, 0.5, 0.75, 4.0]),
    ];
    same_as_json(&splines, "<f8", true, "<u8");
    same_as_json(&splines, "<f4", true, "<i8");
    // A second dimension of 1 is the same as none.
    same_as_json(&splines, "<f8", false, "<i8");
}

/// `IN.knots.npy` gives each point its knot: the output is that of the same splines as
/// JSON with explicit knots, a periodic spline's closing knot at its last knot plus the
/// mean of its gaps; a knots file of the wrong length is one line naming it.
#[test]
fn per_point_knots_file_gives_the_json_output() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let points = [
        0.0, 0.0, 1.0, 2.0, 3.0, 3.0, 6.0, 3.0, 8.0, 0.0, 0.5, -1.0, 2.0, 0.25, 4.0, 4.0,
    ];
    let knots = [0.0, 0.5, 2.0, 2.25, 4.0, 1.0, 3.0, 4.0];
    std::fs::write(d.join("in.npy"), npy("<f8", &[8, 2], &f8(&points))).unwrap();
    std::fs::write(d.join("in.offsets.npy"), npy("<u8", &[2], &u8s(&[0, 5]))).unwrap();
    std::fs::write(d.join("in.knots.npy"), npy("<f8", &[8], &f8(&knots))).unwrap();
    for (end, closing) in [("natural", None), ("periodic", Some((5.0, 5.5)))] {
        let list = |k: &[f64], close: Option<f64>| {
            let mut k: Vec<String> = k.iter().map(|v| format!("{v:?}")).collect();
            k.extend(close.map(|c| format!("{c:?}")));
            k.join(",")
        };
        let text = format!(
            r#"{{"splines":[{{"points":[[0,0],[1,2],[3,3],[6,3],[8,0]],"knots":[{}]}},{{"points":[[0.5,-1],[2,0.25],[4,4]],"knots":[{}]}}]}}"#,
            list(&knots[..5], closing.map(|c| c.0)),
            list(&knots[5..], closing.map(|c| c.1)),
        );
        std::fs::write(d.join("in.json"), text).unwrap();
        for (input, out) in [("in.npy", "npy.csv"), ("in.json", "json.csv")] {
            let o = eval(d, input, out, &["--end", end]);
            assert!(
                o.status.success(),
                "{end} {input}: {}",
                String::from_utf8_lossy(&o.stderr)
            );
        }
        let (a, b) = (
            std::fs::read(d.join("npy.csv")).unwrap(),
            std::fs::read(d.join("json.csv")).unwrap(),
        );
        assert!(
            a.len() > 100 && a == b,
            "{end}: NPY with knots and JSON outputs differ"
        );
    }
    std::fs::write(d.join("in.knots.npy"), npy("<f8", &[7], &f8(&knots[..7]))).unwrap();
    let o = eval(d, "in.npy", "bad.csv", &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("in.knots.npy") && err.contains("expected 8 knots"),
        "{err}"
    );
    assert!(!d.join("bad.csv").exists());
}

/// One bad input: what it tests, its files, and what the one-line error must contain.
struct Case {
    what: &'static str,
    files: Vec<(&'static str, Vec<u8>)>,
    expect: &'static [&'static str],
}

#[test]
fn bad_npy_input_fails_with_one_line_and_no_output() {
    let six = f8(&[0.0, 0.0, 1.0, 1.0, 2.0, 0.0, 3.0, 3.0, 4.0, 0.0, 5.0, 5.0]);
    let points = |data: &[u8]| ("in.npy", npy("<f8", &[6, 2], data));
    let offsets = |o: &[u64]| ("in.offsets.npy", npy("<u8", &[o.len()], &u8s(o)));
    let cases = [
        Case {
            what: "wrong dtype",
            files: vec![("in.npy", npy("<i4", &[2, 2], &[0; 16])), offsets(&[0])],
            expect: &["in.npy: ", "expected float32 or float64, found '<i4'"],
        },
        Case {
            what: "3-D shape",
            files: vec![("in.npy", npy("<f8", &[2, 3, 2], &six)), offsets(&[0])],
            expect: &["in.npy: ", "found (2, 3, 2)"],
        },
        Case {
            what: "dim 5",
            files: vec![("in.npy", npy("<f8", &[2, 5], &six[..80])), offsets(&[0])],
            expect: &["in.npy: ", "5 coordinates", "1 to 4"],
        },
        Case {
            what: "offsets not increasing",
            files: vec![points(&six), offsets(&[0, 3, 2])],
            expect: &[
                "in.offsets.npy: ",
                "offset 2 (2) is not greater than offset 1 (3)",
            ],
        },
        Case {
            what: "offset past the end",
            files: vec![points(&six), offsets(&[0, 2, 9])],
            expect: &[
                "in.offsets.npy: ",
                "offset 2 (9) is past the end (6 points)",
            ],
        },
        Case {
            what: "missing offsets file",
            files: vec![points(&six)],
            expect: &["in.npy: ", "in.offsets.npy", "missing", "first point"],
        },
        Case {
            what: "a spline of one point",
            files: vec![points(&six), offsets(&[0, 5])],
            expect: &["spline 1: ", "at least 2 points, got 1"],
        },
    ];
    let mut failures = Vec::new();
    for case in &cases {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        for (name, bytes) in &case.files {
            std::fs::write(d.join(name), bytes).unwrap();
        }
        let o = eval(
            d,
            "in.npy",
            "out.csv",
            &["--end", "not-a-knot", "--knots", "chordal"],
        );
        let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
        let mut bad = Vec::new();
        if o.status.code() != Some(2) {
            bad.push(format!("exit status {:?}", o.status));
        }
        if stderr.lines().count() != 1 || !stderr.ends_with('\n') {
            bad.push(format!("stderr is not one line: {stderr:?}"));
        }
        if !stderr.starts_with("hermite: ") {
            bad.push(format!(
                "stderr does not start with \"hermite: \": {stderr:?}"
            ));
        }
        for want in case.expect {
            if !stderr.contains(want) {
                bad.push(format!("stderr lacks {want:?}: {stderr:?}"));
            }
        }
        let mut inputs: Vec<String> = case.files.iter().map(|(n, _)| n.to_string()).collect();
        inputs.sort();
        let files = listing(d);
        if files != inputs {
            bad.push(format!(
                "files: {files:?}, expected only the inputs {inputs:?}"
            ));
        }
        if !bad.is_empty() {
            failures.push(format!("{}: {}", case.what, bad.join("; ")));
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} bad NPY inputs mishandled:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
}
