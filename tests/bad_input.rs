//! The command line's contract for bad input (DESIGN §3): a one-line error naming the
//! spline and the problem, a non-zero exit, no panic and no partial output file; and the
//! happy path of every output format.

mod common;

use std::path::Path;
use std::process::{Command, Output};

use hermite::{Batch, Derivatives, End, Error, Knots, Problem, Sampling};

const HERMITE: &str = env!("CARGO_BIN_EXE_hermite");

/// Runs `hermite eval INPUT -o OUT --backend cpu ARGS...` in `dir`.
fn eval(dir: &Path, input: &str, out: &str, args: &[&str]) -> Output {
    std::fs::create_dir_all("/tmp/xdg").ok();
    Command::new(HERMITE)
        .current_dir(dir)
        .env("XDG_RUNTIME_DIR", "/tmp/xdg")
        .args(["eval", input, "-o", out, "--backend", "cpu"])
        .args(args)
        .output()
        .expect("hermite runs")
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

/// The longest error line allowed, in characters.
const MOST_CHARACTERS: usize = 200;

/// What is wrong with `stderr` as an error: anything but one line, ended, of fewer than
/// [`MOST_CHARACTERS`] characters.
fn not_one_short_line(stderr: &str) -> Option<String> {
    let lines: Vec<&str> = stderr.lines().collect();
    if lines.len() != 1 || !stderr.ends_with('\n') {
        return Some(format!("stderr is not one line: {stderr:?}"));
    }
    let n = lines[0].chars().count();
    (n >= MOST_CHARACTERS).then(|| format!("an error line of {n} characters: {stderr:?}"))
}

/// Asserts that `stderr` is one short error line (see [`not_one_short_line`]).
fn assert_one_short_line(stderr: &str, what: &str) {
    if let Some(bad) = not_one_short_line(stderr) {
        panic!("{what}: {bad}");
    }
}

/// One bad input: its file name and contents, extra arguments, and what the error must say.
struct Case {
    what: &'static str,
    file: &'static str,
    text: &'static str,
    args: &'static [&'static str],
    /// Substrings the one-line error must contain (the spline index and the problem).
    expect: &'static [&'static str],
}

const fn case(
    what: &'static str,
    file: &'static str,
    text: &'static str,
    args: &'static [&'static str],
    expect: &'static [&'static str],
) -> Case {
    Case {
        what,
        file,
        text,
        args,
        expect,
    }
}

const CASES: &[Case] = &[
    case(
        "malformed JSON",
        "in.json",
        "{\"splines\": [\n  {\"points\": [[0, 0], [1, 1]]},\n  {\"points\": [[0, 0] [1, 1]]}\n]}",
        &[],
        &["in.json", "line 3", "column"],
    ),
    case(
        "JSON cut short",
        "in.json",
        r#"{"splines": ["#,
        &[],
        &["in.json", "line 1", "column"],
    ),
    case(
        "JSON NaN literal",
        "in.json",
        r#"{"splines":[{"points":[[0,0],[NaN,1]]}]}"#,
        &[],
        &["line 1", "column"],
    ),
    case(
        "JSON number out of range (1e999)",
        "in.json",
        r#"{"splines":[{"points":[[0,0],[1e999,1]]}]}"#,
        &[],
        &["out of range", "line 1", "column"],
    ),
    case(
        "JSON infinite knot (1e999)",
        "in.json",
        r#"{"splines":[{"points":[[0],[1],[2]],"knots":[0,1,1e999]}]}"#,
        &[],
        &["out of range", "line 1", "column"],
    ),
    case(
        "malformed CSV row",
        "in.csv",
        "spline,x,y\n0,0,0\n0,1,1\n0,2,zero\n",
        &[],
        &["in.csv", "line 4", "not a number"],
    ),
    case(
        "a typo in a header-less CSV's first row (not taken for a header)",
        "in.csv",
        "0,1,2x\n0,2,3\n0,4,1\n",
        &["--samples", "1"],
        &["in.csv", "line 1", "'2x' is not a number"],
    ),
    case(
        "CSV rows of a spline not contiguous",
        "in.csv",
        "a,0,0\na,1,1\nb,0,0\nb,1,1\na,2,2\n",
        &[],
        &["line 5", "contiguous"],
    ),
    case("empty JSON file", "in.json", "", &[], &["in.json", "empty"]),
    case(
        "empty CSV file",
        "in.csv",
        "\n  \n",
        &[],
        &["in.csv", "empty"],
    ),
    case(
        "unknown input format",
        "in.txt",
        "0,0,0\n0,1,1\n",
        &[],
        &["in.txt", "format"],
    ),
    case(
        "dimension above 4 (JSON)",
        "in.json",
        r#"{"splines":[{"points":[[0,0,0,0,0],[1,1,1,1,1]]}]}"#,
        &[],
        &["spline 0:", "5 coordinates", "1 to 4"],
    ),
    case(
        "dimension above 4 (CSV)",
        "in.csv",
        "0,0,0,0,0,0\n0,1,1,1,1,1\n",
        &[],
        &["line 1", "5 coordinates"],
    ),
    case(
        "mixed dimensions within a spline",
        "in.json",
        r#"{"splines":[{"points":[[0,0],[1,1,1]]}]}"#,
        &[],
        &["spline 0:", "point 1", "3 coordinates", "expected 2"],
    ),
    case(
        "mixed dimensions across splines (JSON)",
        "in.json",
        r#"{"splines":[{"points":[[0,0],[1,1]]},{"points":[[0],[1]]}]}"#,
        &[],
        &["spline 1:", "point 0", "1 coordinates", "expected 2"],
    ),
    case(
        "mixed dimensions across splines (CSV)",
        "in.csv",
        "0,0,0\n0,1,1\n1,0\n1,1\n",
        &[],
        &["spline 1:", "point 0", "expected 2"],
    ),
    case(
        "NaN value (CSV)",
        "in.csv",
        "0,0,0\n0,1,1\n1,0,0\n1,nan,1\n",
        &[],
        &["spline 1:", "point 1", "not finite", "NaN"],
    ),
    case(
        "infinite value (CSV)",
        "in.csv",
        "0,0,0\n0,1,inf\n",
        &[],
        &["spline 0:", "point 1", "not finite", "inf"],
    ),
    case(
        "explicit knots of the wrong count",
        "in.json",
        r#"{"splines":[{"points":[[0,0],[1,1],[2,0]],"knots":[0,1]}]}"#,
        &[],
        &["spline 0:", "2 knots", "expected 3"],
    ),
    case(
        "periodic explicit knots need n + 1",
        "in.json",
        r#"{"splines":[{"points":[[0,0],[1,1],[2,0]]},{"points":[[0,0],[1,1],[2,0]],"end":"periodic","knots":[0,1,2]}]}"#,
        &[],
        &["spline 1:", "3 knots", "expected 4"],
    ),
    case(
        "periodic with fewer than 2 points",
        "in.json",
        r#"{"splines":[{"points":[[0,0]],"end":"periodic"}]}"#,
        &[],
        &["spline 0:", "got 1", "periodic", "at least 2"],
    ),
    case(
        "coincident points with chordal knots",
        "in.json",
        r#"{"splines":[{"points":[[0,0],[1,1]]},{"points":[[0,0],[1,1],[1,1],[2,0]],"knots":"chordal"}]}"#,
        &[],
        &["spline 1:", "points 1 and 2", "coincide", "chordal"],
    ),
    case(
        "coincident points with centripetal knots",
        "in.json",
        r#"{"splines":[{"points":[[0,0],[1,1],[1,1],[2,0]],"knots":"centripetal"}]}"#,
        &[],
        &["spline 0:", "points 1 and 2", "coincide", "centripetal"],
    ),
    case(
        "coincident points with chordal knots from --knots (CSV)",
        "in.csv",
        "0,0\n0,1\n0,1\n",
        &["--knots", "chordal"],
        &["spline 0:", "points 1 and 2", "coincide", "chordal"],
    ),
    case(
        "periodic closing chord of zero length (last point = first)",
        "in.json",
        r#"{"splines":[{"points":[[0,0],[1,1]]},{"points":[[0,0],[1,1],[0,0]],"end":"periodic","knots":"centripetal"}]}"#,
        &[],
        &["spline 1:", "coincide", "centripetal"],
    ),
    case(
        "knots too close",
        "in.json",
        r#"{"splines":[{"points":[[0],[1],[2],[3]],"knots":[0,1,1.00000000000001,2]}]}"#,
        &[],
        &["spline 0:", "knots 1 and 2", "too close"],
    ),
    case(
        "fewer than 2 points",
        "in.json",
        r#"{"splines":[{"points":[[0,0],[1,1]]},{"points":[[0,0],[1,1]]},{"points":[[0,0]]}]}"#,
        &[],
        &["spline 2:", "got 1", "at least 2"],
    ),
    case(
        "no points",
        "in.json",
        r#"{"splines":[{"points":[]}]}"#,
        &[],
        &["spline 0:", "got 0", "at least 2"],
    ),
    case(
        "fewer than 2 points (CSV)",
        "in.csv",
        "0,0,0\n0,1,1\n1,5,5\n",
        &[],
        &["spline 1:", "got 1", "at least 2"],
    ),
    case(
        "knots not increasing",
        "in.json",
        r#"{"splines":[{"points":[[0],[1],[2]],"knots":[0,2,1]}]}"#,
        &[],
        &["spline 0:", "knots not increasing", "knot 2"],
    ),
    case(
        "knots repeated",
        "in.json",
        r#"{"splines":[{"points":[[0],[1],[2],[3]],"knots":[0,1,1,2]}]}"#,
        &[],
        &["spline 0:", "knots not increasing", "knot 2"],
    ),
    case(
        "wrong tangent count",
        "in.json",
        r#"{"splines":[{"points":[[0],[1],[2]],"tangents":[[0],[1]]}]}"#,
        &[],
        &["spline 0:", "2 tangents", "3 points"],
    ),
    case(
        "tangent of the wrong dimension",
        "in.json",
        r#"{"splines":[{"points":[[0,0],[1,1]],"tangents":[[0,0],[1]]}]}"#,
        &[],
        &["spline 0:", "tangent 1", "coordinates"],
    ),
    case(
        "start_tangent of the wrong dimension",
        "in.json",
        r#"{"splines":[{"points":[[0,0],[1,1]],"end":"clamped","start_tangent":[1,2,3]}]}"#,
        &[],
        &["spline 0:", "start_tangent", "coordinates"],
    ),
    case(
        "tangents together with end",
        "in.json",
        r#"{"splines":[{"points":[[0],[1]],"tangents":[[0],[1]],"end":"natural"}]}"#,
        &[],
        &["spline 0:", "tangents", "end"],
    ),
    case(
        "unknown end",
        "in.json",
        r#"{"splines":[{"points":[[0],[1],[2]]},{"points":[[0],[1],[2]],"end":"loose"}]}"#,
        &[],
        &["spline 1:", "unknown end", "loose"],
    ),
    case(
        "an unknown end of 150 characters (cut short in the message)",
        "in.json",
        r#"{"splines":[{"points":[[0],[1],[2]],"end":"looselooselooselooselooselooselooselooselooselooselooselooselooselooselooselooselooselooselooselooselooselooselooselooselooselooselooselooselooseloose"}]}"#,
        &[],
        &["spline 0:", "unknown end 'looseloose", "...'"],
    ),
    case(
        "an end pair of the wrong length",
        "in.json",
        r#"{"splines":[{"points":[[0],[1],[2]],"end":["natural","natural","natural"]}]}"#,
        &[],
        &["spline 0:", "[START, END]", "not 3"],
    ),
    case(
        "an unknown condition in an end pair",
        "in.json",
        r#"{"splines":[{"points":[[0],[1],[2]]},{"points":[[0],[1],[2]],"end":["natural","loose"]}]}"#,
        &[],
        &["spline 1:", "unknown end", "loose"],
    ),
    case(
        "an unknown key in an end pair",
        "in.json",
        r#"{"splines":[{"points":[[0],[1],[2]],"end":[{"third":[1]},"natural"]}]}"#,
        &[],
        &["spline 0:", "unknown end", "third"],
    ),
    case(
        "a first derivative of the wrong dimension in an end pair",
        "in.json",
        r#"{"splines":[{"points":[[0,0],[1,1],[2,0]],"end":[{"first":[1,0,0]},"natural"]}]}"#,
        &[],
        &[
            "spline 0:",
            "first derivative at the start",
            "3 coordinates",
            "expected 2",
        ],
    ),
    case(
        "a second derivative of the wrong dimension in an end pair",
        "in.json",
        r#"{"splines":[{"points":[[0,0],[1,1],[2,0]],"end":["not-a-knot",{"second":[1]}]}]}"#,
        &[],
        &[
            "spline 0:",
            "second derivative at the end",
            "1 coordinates",
            "expected 2",
        ],
    ),
    case(
        "a derivative that is not numbers in an end pair",
        "in.json",
        r#"{"splines":[{"points":[[0],[1],[2]],"end":[{"first":"up"},"natural"]}]}"#,
        &[],
        &["spline 0:", "first", "array of numbers"],
    ),
    case(
        "pchip with explicit tangents",
        "in.json",
        r#"{"splines":[{"points":[[0],[1],[2]],"end":"pchip","tangents":[[1],[1],[1]]}]}"#,
        &[],
        &["spline 0:", "tangents exclude end"],
    ),
    case(
        "an end pair from --end of the wrong dimension",
        "in.csv",
        "0,0,0\n0,1,1\n0,2,0\n",
        &["--end", r#"["natural", {"first": [1]}]"#],
        &["spline 0:", "first derivative at the end", "expected 2"],
    ),
    case(
        "an end pair from --end that is not JSON",
        "in.csv",
        "0,0\n0,1\n",
        &["--end", "[natural"],
        &["--end", "end pair"],
    ),
    case(
        "unknown end from --end",
        "in.csv",
        "0,0\n0,1\n",
        &["--end", "loose"],
        &["--end", "unknown end", "loose"],
    ),
    case(
        "unknown knots",
        "in.json",
        r#"{"splines":[{"points":[[0],[1],[2]],"knots":"even"}]}"#,
        &[],
        &["spline 0:", "unknown knots", "even"],
    ),
    case(
        "unknown key",
        "in.json",
        r#"{"splines":[{"points":[[0],[1]],"colour":"red"}]}"#,
        &[],
        &["unknown field", "colour", "line 1"],
    ),
    case(
        "--samples 0",
        "in.json",
        r#"{"splines":[{"points":[[0],[1],[2]]}]}"#,
        &["--samples", "0"],
        &["samples", "at least 1"],
    ),
    case(
        "output too large for memory",
        "in.json",
        r#"{"splines":[{"points":[[0,0],[1,1],[2,0]]},{"points":[[0,0],[1,1],[2,0],[3,3]]},{"points":[[0,0],[1,1],[2,0]],"end":"periodic"}]}"#,
        &["--samples", "4000000000"],
        &["too large", "bytes"],
    ),
    case(
        "output too large for memory (npy, with derivatives)",
        "in.json",
        r#"{"splines":[{"points":[[0,0],[1,1],[2,0]]},{"points":[[0,0],[1,1],[2,0]]}]}"#,
        &[
            "--samples",
            "4000000000",
            "--format",
            "npy",
            "--derivatives",
        ],
        &["too large", "bytes"],
    ),
];

/// One check of one case; returns what is wrong.
fn check(case: &Case) -> Vec<String> {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join(case.file), case.text).unwrap();
    let out = eval(dir.path(), case.file, "out.csv", case.args);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    let mut bad = Vec::new();
    match out.status.code() {
        Some(0) => bad.push("exit code 0".to_string()),
        Some(101) => bad.push("exit code 101 (a panic)".to_string()),
        None => bad.push(format!("killed: {:?}", out.status)),
        _ => {}
    }
    bad.extend(not_one_short_line(&stderr));
    for want in case.expect {
        if !stderr.contains(want) {
            bad.push(format!("stderr lacks {want:?}: {stderr:?}"));
        }
    }
    if stderr.contains("panicked") {
        bad.push(format!("panic: {stderr:?}"));
    }
    if dir.path().join("out.csv").exists() {
        bad.push("OUT exists".into());
    }
    let files = listing(dir.path());
    if files != [case.file] {
        bad.push(format!("files left behind: {files:?}"));
    }
    bad
}

#[test]
fn bad_inputs_fail_with_one_line_and_no_output() {
    let mut failures = Vec::new();
    for case in CASES {
        let bad = check(case);
        if !bad.is_empty() {
            failures.push(format!("{}: {}", case.what, bad.join("; ")));
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} bad inputs mishandled:\n{}",
        failures.len(),
        CASES.len(),
        failures.join("\n")
    );
}

/// A periodic spline whose last point equals its first has a zero closing chord: the
/// error must name the two points that coincide, the last (2) and the first (0), not a
/// point 3 that does not exist.
#[test]
fn periodic_closing_chord_names_existing_points() {
    let case = case(
        "periodic closing chord of zero length (last point = first)",
        "in.json",
        r#"{"splines":[{"points":[[0,0],[1,1],[0,0]],"end":"periodic","knots":"chordal"}]}"#,
        &[],
        &["spline 0:", "points 2 and 0", "coincide", "chordal"],
    );
    let bad = check(&case);
    assert!(bad.is_empty(), "{}", bad.join("; "));
}

/// The too-large refusal comes before any allocation: it is immediate, and the byte count
/// it names is what was being sized: all the samples (9·S + 3 of them, dim 2, f32), or, where
/// output is streamed, one chunk — at least the smallest spline's samples (2·S + 1).
#[test]
fn too_large_is_refused_before_allocating_and_names_the_bytes() {
    let dir = tempfile::tempdir().unwrap();
    // Three splines of 2, 3 and 4 segments, dim 2: (9 · S + 3) samples.
    let text = r#"{"splines":[{"points":[[0,0],[1,1],[2,0]]},{"points":[[0,0],[1,1],[2,0],[3,3]]},{"points":[[0,0],[1,1],[2,0],[4,4]],"end":"periodic"}]}"#;
    std::fs::write(dir.path().join("in.json"), text).unwrap();
    for out_name in ["out.npy", "out.csv", "out.json"] {
        let started = std::time::Instant::now();
        let out = eval(
            dir.path(),
            "in.json",
            out_name,
            &["--samples", "4000000000"],
        );
        assert!(
            started.elapsed().as_secs() < 20,
            "refusal took {:?}",
            started.elapsed()
        );
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_ne!(out.status.code(), Some(0), "{stderr}");
        assert_one_short_line(&stderr, out_name);
        let s = 4_000_000_000u128;
        let (smallest, total) = ((2 * s + 1) * 8, (9 * s + 3) * 8);
        let named: u128 = stderr
            .split("needs ")
            .nth(1)
            .and_then(|r| r.split(" bytes").next())
            .and_then(|n| n.parse().ok())
            .unwrap_or_else(|| panic!("no 'needs N bytes' in {stderr:?}"));
        assert!(
            (smallest..=total).contains(&named),
            "{named} bytes named, expected {smallest} to {total}: {stderr:?}"
        );
        assert_eq!(listing(dir.path()), ["in.json"], "{out_name}");
    }
}

/// The library refuses too: sizes are checked before anything is allocated.
#[test]
fn library_refuses_too_large_before_allocating() {
    let mut batch = Batch::new(4).unwrap();
    let points: Vec<f64> = (0..400).map(f64::from).collect();
    for _ in 0..10 {
        batch.push(&points, End::Natural, &Knots::Uniform).unwrap();
    }
    let curves = hermite::solve(batch);
    // 10 splines x 99 segments x (2^32 - 1) samples x 4 coordinates x 4 bytes, twice.
    let want = (990 * u128::from(u32::MAX) + 10) * 16 * 2;
    let e = hermite::cpu::evaluate(&curves, &Sampling::PerSegment(u32::MAX), Derivatives::First)
        .unwrap_err();
    assert!(
        matches!(e, Error::TooLarge { bytes, .. } if bytes == want),
        "{e}"
    );
    assert!(e.to_string().contains(&format!("{want} bytes")), "{e}");
    let e = hermite::cpu::reference(&curves, &Sampling::PerSegment(u32::MAX), Derivatives::None)
        .unwrap_err();
    assert!(matches!(e, Error::TooLarge { .. }), "{e}");
    let e = hermite::Layout::new(&curves, &Sampling::PerSegment(0), Derivatives::None).unwrap_err();
    assert!(e.to_string().contains("at least 1"), "{e}");
}

/// NaN tangents cannot be written in CSV (and JSON has no NaN): through the API they are
/// refused, naming the spline and the tangent.
#[test]
fn nan_tangents_are_refused_by_the_api() {
    let mut batch = Batch::new(2).unwrap();
    batch
        .push(&[0.0, 0.0, 1.0, 1.0], End::Natural, &Knots::Uniform)
        .unwrap();
    let e = batch
        .push(
            &[0.0, 0.0, 1.0, 1.0, 2.0, 0.0],
            End::Tangents(vec![1.0, 0.0, f64::NAN, 1.0, 0.0, 0.0]),
            &Knots::Uniform,
        )
        .unwrap_err();
    assert_eq!(e.to_string(), "spline 1: tangent 1 is not finite (NaN)");
    let e = batch
        .push(
            &[0.0, 0.0, 1.0, 1.0],
            End::Clamped {
                start: [0.0; 4],
                end: [f64::INFINITY, 0.0, 0.0, 0.0],
            },
            &Knots::Uniform,
        )
        .unwrap_err();
    assert!(matches!(
        e,
        Error::Spline {
            spline: 1,
            problem: Problem::NotFinite {
                what: "end_tangent",
                ..
            }
        }
    ));
    // Only the first `dim` entries of a clamped tangent are used, so junk beyond is fine.
    batch
        .push(
            &[0.0, 0.0, 1.0, 1.0],
            End::Clamped {
                start: [0.0, 0.0, f64::NAN, f64::NAN],
                end: [0.0; 4],
            },
            &Knots::Uniform,
        )
        .unwrap();
    let e = batch
        .push(
            &[0.0, 0.0, 1.0, 1.0],
            End::Natural,
            &Knots::Explicit(vec![0.0, f64::NAN]),
        )
        .unwrap_err();
    assert_eq!(e.to_string(), "spline 2: knot 1 is not finite (NaN)");
    assert_eq!(batch.len(), 2, "refused splines are not added");
}

/// A failing run leaves an existing OUT (and an existing NPY sibling) byte for byte as it was.
#[test]
fn failing_run_leaves_existing_output_untouched() {
    let bad: &[(&str, &str, &[&str])] = &[
        ("in.json", r#"{"splines": [{"points": [[0,0],"#, &[]),
        ("in.json", r#"{"splines":[{"points":[[0,0]]}]}"#, &[]),
        ("in.csv", "0,0,0\n0,nan,1\n", &[]),
        (
            "in.json",
            r#"{"splines":[{"points":[[0],[1],[2]]}]}"#,
            &["--samples", "0"],
        ),
        (
            "in.json",
            r#"{"splines":[{"points":[[0],[1],[2]]}]}"#,
            &["--samples", "4000000000"],
        ),
    ];
    for out_name in ["out.csv", "out.json", "out.npy"] {
        for (file, text, args) in bad {
            let dir = tempfile::tempdir().unwrap();
            std::fs::write(dir.path().join(file), text).unwrap();
            let before = b"precious bytes\n\x00\x01 not to be lost".to_vec();
            std::fs::write(dir.path().join(out_name), &before).unwrap();
            let sibling = dir.path().join("out.offsets.npy");
            if out_name == "out.npy" {
                std::fs::write(&sibling, &before).unwrap();
            }
            let out = eval(dir.path(), file, out_name, args);
            let stderr = String::from_utf8_lossy(&out.stderr);
            assert_ne!(out.status.code(), Some(0), "{file} {text}: {stderr}");
            assert_one_short_line(&stderr, text);
            assert_eq!(
                std::fs::read(dir.path().join(out_name)).unwrap(),
                before,
                "{out_name} changed by a failing run on {text}"
            );
            let mut want = vec![file.to_string(), out_name.to_string()];
            if out_name == "out.npy" {
                assert_eq!(std::fs::read(&sibling).unwrap(), before);
                want.push("out.offsets.npy".into());
            }
            want.sort();
            assert_eq!(listing(dir.path()), want, "{text}");
        }
    }
}

/// An output path that cannot be created gives a one-line I/O error and no stray file.
#[test]
fn unwritable_output_is_one_line() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("in.json"),
        r#"{"splines":[{"points":[[0],[1],[2]]}]}"#,
    )
    .unwrap();
    let out = eval(dir.path(), "in.json", "missing/dir/out.csv", &[]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_ne!(out.status.code(), Some(0));
    assert_ne!(out.status.code(), Some(101), "{stderr}");
    assert_one_short_line(&stderr, "missing/dir/out.csv");
    assert!(stderr.contains("missing/dir/out.csv"), "{stderr:?}");
    assert_eq!(listing(dir.path()), ["in.json"]);
}

// ---- the happy path -------------------------------------------------------------------

/// Three splines: natural with 4 points (3 segments), periodic with 3 points and chordal
/// knots (3 segments), explicit tangents with 2 points (1 segment).
const GOOD: &str = r#"{"splines": [
  {"points": [[0, 0], [1, 2], [3, 3], [6, 3]]},
  {"points": [[0, 0], [4, 0], [4, 3]], "end": "periodic", "knots": "chordal"},
  {"points": [[1, 1], [2, 5]], "tangents": [[1, 0], [0, 1]]}
]}"#;
const SEGMENTS: [usize; 3] = [3, 3, 1];
const FIRST: [[f32; 2]; 3] = [[0.0, 0.0], [0.0, 0.0], [1.0, 1.0]];
/// The final sample of each spline: its last point (periodic: the first point again).
const LAST: [[f32; 2]; 3] = [[6.0, 3.0], [0.0, 0.0], [2.0, 5.0]];
/// The final knot of each spline (periodic chordal: 4 + 3 + 5).
const LAST_T: [f64; 3] = [3.0, 12.0, 1.0];

fn good_dir() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("in.json"), GOOD).unwrap();
    dir
}

fn succeed(dir: &Path, input: &str, out: &str, args: &[&str]) {
    let run = eval(dir, input, out, args);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(0), "{stderr}");
    assert!(stderr.lines().count() <= 1, "{stderr:?}");
}

fn close(a: f32, b: f32) -> bool {
    (a - b).abs() <= 1e-5 * (1.0 + b.abs())
}

#[test]
fn csv_output() {
    let dir = good_dir();
    let per = 5;
    succeed(dir.path(), "in.json", "out.csv", &["--samples", "5"]);
    let text = std::fs::read_to_string(dir.path().join("out.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("spline,segment,t,x,y"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    for (s, &m) in SEGMENTS.iter().enumerate() {
        let mine: Vec<&Vec<f64>> = rows.iter().filter(|r| r[0] == s as f64).collect();
        assert_eq!(mine.len(), m * per + 1, "spline {s}");
        let (first, last) = (mine[0], mine[mine.len() - 1]);
        assert_eq!((first[1], first[2]), (0.0, 0.0));
        assert_eq!(
            last[1],
            (m - 1) as f64,
            "last sample is in the last segment"
        );
        assert!(
            (last[2] - LAST_T[s]).abs() < 1e-12,
            "spline {s} ends at t {}",
            last[2]
        );
        for c in 0..2 {
            assert!(
                close(first[3 + c] as f32, FIRST[s][c]),
                "spline {s}: {first:?}"
            );
            assert!(
                close(last[3 + c] as f32, LAST[s][c]),
                "spline {s}: {last:?}"
            );
        }
        // t rises through each spline; segment numbers run 0..m in order.
        assert!(
            mine.windows(2)
                .all(|w| w[1][2] > w[0][2] && w[1][1] >= w[0][1])
        );
    }
    assert_eq!(rows.len(), 3 * 5 + 1 + 3 * 5 + 1 + 5 + 1);
}

#[test]
fn csv_output_with_derivatives_from_csv_input() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("in.csv"),
        "spline,x,y\na,0,0\na,1,2\na,3,3\nb,5,5\nb,6,6\n",
    )
    .unwrap();
    succeed(
        dir.path(),
        "in.csv",
        "out.csv",
        &["--samples", "4", "--derivatives", "--end", "not-a-knot"],
    );
    let text = std::fs::read_to_string(dir.path().join("out.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("spline,segment,t,x,y,dx,dy"));
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), (2 * 4 + 1) + (4 + 1));
    // Spline 1 is the line from (5, 5) to (6, 6): slope (1, 1) everywhere.
    for r in rows.iter().filter(|r| r.starts_with("1,")) {
        let v: Vec<f32> = r.split(',').map(|v| v.parse().unwrap()).collect();
        assert!(close(v[5], 1.0) && close(v[6], 1.0), "{r}");
    }
}

#[test]
fn json_output() {
    let dir = good_dir();
    succeed(dir.path(), "in.json", "out.json", &["--samples", "7"]);
    let v = common::parse_json_output(&dir.path().join("out.json"));
    let splines = v["splines"].as_array().unwrap();
    assert_eq!(splines.len(), 3);
    for (s, &m) in SEGMENTS.iter().enumerate() {
        let t = splines[s]["t"].as_array().unwrap();
        let points = splines[s]["points"].as_array().unwrap();
        assert_eq!(t.len(), m * 7 + 1, "spline {s}");
        assert_eq!(points.len(), m * 7 + 1, "spline {s}");
        assert!(points.iter().all(|p| p.as_array().unwrap().len() == 2));
        assert!((t[t.len() - 1].as_f64().unwrap() - LAST_T[s]).abs() < 1e-12);
        let last = points[points.len() - 1].as_array().unwrap();
        for c in 0..2 {
            assert!(close(last[c].as_f64().unwrap() as f32, LAST[s][c]));
        }
        assert!(splines[s].get("derivatives").is_none());
    }
    succeed(
        dir.path(),
        "in.json",
        "d.json",
        &["--samples", "2", "--derivatives"],
    );
    let v: serde_json::Value = common::parse_json_output(&dir.path().join("d.json"));
    for (s, &m) in SEGMENTS.iter().enumerate() {
        let d = v["splines"][s]["derivatives"].as_array().unwrap();
        assert_eq!(d.len(), m * 2 + 1);
    }
}

#[test]
fn npy_output_with_offsets_sibling() {
    let dir = good_dir();
    let per = 6;
    succeed(dir.path(), "in.json", "out.npy", &["--samples", "6"]);
    assert_eq!(
        listing(dir.path()),
        ["in.json", "out.npy", "out.offsets.npy"]
    );
    let total: usize = SEGMENTS.iter().map(|m| m * per + 1).sum();
    let (descr, shape, data) = common::read_npy(&dir.path().join("out.npy"));
    assert_eq!(descr, "<f4");
    assert_eq!(shape, [total, 2]);
    assert_eq!(data.len(), total * 2 * 4);
    let values: Vec<f32> = data
        .chunks_exact(4)
        .map(|b| f32::from_le_bytes(b.try_into().unwrap()))
        .collect();
    let (descr, shape, data) = common::read_npy(&dir.path().join("out.offsets.npy"));
    assert_eq!(descr, "<u8");
    assert_eq!(shape, [3]);
    let offsets: Vec<u64> = data
        .chunks_exact(8)
        .map(|b| u64::from_le_bytes(b.try_into().unwrap()))
        .collect();
    let mut want = vec![0u64];
    for m in &SEGMENTS[..2] {
        want.push(want[want.len() - 1] + (m * per + 1) as u64);
    }
    assert_eq!(offsets, want);
    for s in 0..3 {
        let start = offsets[s] as usize;
        let end = offsets.get(s + 1).map_or(total, |&o| o as usize);
        for c in 0..2 {
            assert!(close(values[start * 2 + c], FIRST[s][c]), "spline {s}");
            assert!(close(values[(end - 1) * 2 + c], LAST[s][c]), "spline {s}");
        }
    }
    // --format npy overrides the extension; derivatives go to a third sibling.
    succeed(
        dir.path(),
        "in.json",
        "d.bin",
        &["--samples", "6", "--format", "npy", "--derivatives"],
    );
    let (_, shape, _) = common::read_npy(&dir.path().join("d.bin"));
    assert_eq!(shape, [total, 2]);
    let (_, shape, _) = common::read_npy(&dir.path().join("d.derivatives.npy"));
    assert_eq!(shape, [total, 2]);
    let (_, shape, _) = common::read_npy(&dir.path().join("d.offsets.npy"));
    assert_eq!(shape, [3]);
}

/// An empty `splines` list is valid: exit 0, a CSV of the header only, an empty JSON list.
#[test]
fn empty_splines_list_is_valid() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("in.json"), r#"{"splines": []}"#).unwrap();
    succeed(dir.path(), "in.json", "out.csv", &[]);
    let text = std::fs::read_to_string(dir.path().join("out.csv")).unwrap();
    assert_eq!(text.lines().collect::<Vec<_>>(), ["spline,segment,t,x,y"]);
    succeed(dir.path(), "in.json", "out.json", &[]);
    let v: serde_json::Value = common::parse_json_output(&dir.path().join("out.json"));
    assert_eq!(v["splines"].as_array().map(Vec::len), Some(0));
}

/// INPUT `-` reads standard input (JSON when it starts with `{`).
#[test]
fn standard_input() {
    use std::io::Write;
    let dir = tempfile::tempdir().unwrap();
    let mut child = Command::new(HERMITE)
        .current_dir(dir.path())
        .env("XDG_RUNTIME_DIR", "/tmp/xdg")
        .args([
            "eval",
            "-",
            "-o",
            "out.csv",
            "--backend",
            "cpu",
            "--samples",
            "3",
        ])
        .stdin(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(GOOD.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(dir.path().join("out.csv")).unwrap();
    assert_eq!(text.lines().count(), 1 + (3 * 3 + 1) * 2 + (3 + 1));
}

/// Links planted at every name the output goes to (the destination and its NPY siblings)
/// are replaced, never followed: their target keeps its bytes. (Temporary names are random
/// and created exclusively; `io::atomic`'s unit test plants a link at one.)
#[cfg(unix)]
#[test]
fn planted_links_at_output_names_are_never_followed() {
    let dir = good_dir();
    let victim = dir.path().join("victim.txt");
    std::fs::write(&victim, "precious").unwrap();
    for (out, siblings) in [
        ("out.csv", &[][..]),
        ("out.json", &[]),
        ("out.npy", &["out.offsets.npy", "out.derivatives.npy"]),
    ] {
        for name in std::iter::once(&out).chain(siblings) {
            std::os::unix::fs::symlink(&victim, dir.path().join(name)).unwrap();
        }
        succeed(
            dir.path(),
            "in.json",
            out,
            &["--derivatives", "--samples", "3"],
        );
        assert_eq!(
            std::fs::read_to_string(&victim).unwrap(),
            "precious",
            "{out}"
        );
        for name in std::iter::once(&out).chain(siblings) {
            let meta = std::fs::symlink_metadata(dir.path().join(name)).unwrap();
            assert!(meta.file_type().is_file(), "{name} is not a regular file");
        }
    }
    let mut left = listing(dir.path());
    left.retain(|n| n.starts_with('.'));
    assert!(left.is_empty(), "temporary files left: {left:?}");
}

/// `--at PARAMS` gone wrong: each a one-line error naming the problem, exit 2, no output.
#[test]
fn bad_parameters_fail_with_one_line_and_no_output() {
    let cases: [(&str, &str, &[&str], &[&str]); 7] = [
        (
            "p.json",
            r#"{"at": [[0.5], [1]]}"#,
            &[],
            &["parameters are given for 2 splines", "3"],
        ),
        (
            "p.json",
            r#"{"at": [[0.5], [1], [2]]}"#,
            &["--samples", "4"],
            &["--samples, --tolerance, --at and --spacing exclude each other"],
        ),
        (
            "p.json",
            r#"{"at": [[0.5], [1], "x"]}"#,
            &[],
            &["p.json", "line 1"],
        ),
        (
            "p.json",
            r#"{"at": [[0.5], [1], [1e999]]}"#,
            &[],
            &["p.json"],
        ),
        (
            "p.json",
            r#"{"at": [[0.5], [1], [2]], "extra": 1}"#,
            &[],
            &["p.json", "extra"],
        ),
        ("p.txt", "0.5", &[], &["p.txt", "parameter format"]),
        ("missing.json", "", &[], &["missing.json"]),
    ];
    for (name, text, extra, expect) in cases {
        let dir = good_dir();
        if name != "missing.json" {
            std::fs::write(dir.path().join(name), text).unwrap();
        }
        let mut args = vec!["--at", name];
        args.extend_from_slice(extra);
        let out = eval(dir.path(), "in.json", "out.csv", &args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{name} {text}: {stderr}");
        assert_one_short_line(&stderr, &format!("{name} {text}"));
        for want in expect {
            assert!(
                stderr.contains(want),
                "{name} {text}: {stderr:?} lacks {want:?}"
            );
        }
        assert!(
            !dir.path().join("out.csv").exists(),
            "{name} {text}: output written"
        );
    }
    // --extrapolate means nothing without --at.
    let dir = good_dir();
    let out = eval(dir.path(), "in.json", "out.csv", &["--extrapolate", "nan"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--extrapolate applies to --at"));
}

/// `--at` through every format: the parameters come back as `t` (CSV, JSON, OUT.t.npy) and
/// the values are the library's, bit for bit; with `nan`, NaN outside the knots.
#[test]
fn at_parameters_in_every_format() {
    let dir = good_dir();
    let at = r#"{"at": [[0.5, -1, 3, 2.25], [], [0, 1]]}"#;
    std::fs::write(dir.path().join("p.json"), at).unwrap();
    let batch = hermite::io::read_input(
        dir.path().join("in.json").to_str().unwrap(),
        &Default::default(),
    )
    .unwrap();
    let curves = hermite::solve(batch);
    let parameters = hermite::io::read_parameters(&dir.path().join("p.json")).unwrap();
    let sampling = Sampling::at(parameters, hermite::Extrapolate::Nan);
    let want = hermite::cpu::evaluate(&curves, &sampling, Derivatives::Second).unwrap();
    let args = [
        "--at",
        "p.json",
        "--extrapolate",
        "nan",
        "--derivatives",
        "2",
    ];
    succeed(dir.path(), "in.json", "out.csv", &args);
    let text = std::fs::read_to_string(dir.path().join("out.csv")).unwrap();
    let rows: Vec<Vec<&str>> = text
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.len(), 6);
    let ts = ["0.5", "-1", "3", "2.25", "0", "1"];
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r[2], ts[i], "row {i}: t");
        for c in 0..2 {
            let got: f32 = r[3 + c].parse().unwrap();
            let w = want.points[2 * i + c];
            assert!(
                got.to_bits() == w.to_bits() || (got.is_nan() && w.is_nan()),
                "row {i}: {got} vs {w}"
            );
        }
    }
    assert!(
        rows[1][3] == "nan",
        "t = -1 is outside spline 0: {:?}",
        rows[1]
    );
    succeed(dir.path(), "in.json", "out.json", &args);
    let v = common::parse_json_output(&dir.path().join("out.json"));
    let t = |s: usize| -> Vec<f64> {
        v["splines"][s]["t"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    assert_eq!((t(0), t(1)), (vec![0.5, -1.0, 3.0, 2.25], vec![]));
    assert!(v["splines"][2]["second_derivatives"].is_array());
    assert!(
        v["splines"][0]["points"][1][0].is_null(),
        "NaN is null in JSON"
    );
    succeed(dir.path(), "in.json", "out.npy", &args);
    let t = std::fs::read(dir.path().join("out.t.npy")).unwrap();
    let values: Vec<f64> = t[t.len() - 48..]
        .chunks(8)
        .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
        .collect();
    assert_eq!(values, [0.5, -1.0, 3.0, 2.25, 0.0, 1.0]);
    for name in [
        "out.offsets.npy",
        "out.derivatives.npy",
        "out.second_derivatives.npy",
    ] {
        assert!(dir.path().join(name).exists(), "{name}");
    }
}

/// `--tolerance T`: a polyline within T of each curve, whatever the format; the parameters
/// written are the placed ones (CSV t column, JSON "t", OUT.t.npy); bad tolerances are one
/// line and no output.
#[test]
fn tolerance_through_the_command_line() {
    let dir = good_dir();
    // Numbers in their shortest form, and no saturated count: a segment "needs more than
    // 65536 samples".
    let too_fine = "spline 0: segment 0 needs more than 65536 samples for tolerance";
    for (bad, says) in [
        (&["--tolerance", "0"][..], "tolerance"),
        (&["--tolerance", "-1"], "tolerance"),
        (&["--tolerance", "nan"], "tolerance"),
        (&["--tolerance", "inf"], "tolerance"),
        (&["--tolerance", "1e-3", "--samples", "4"], "tolerance"),
        (&["--tolerance=-1e-300"], "finite, not -1e-300"),
        (&["--tolerance", "1e-300"], &format!("{too_fine} 1e-300")),
        (&["--tolerance", "5e-324"], &format!("{too_fine} 5e-324")),
    ] {
        let out = eval(dir.path(), "in.json", "out.csv", bad);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{bad:?}: {stderr}");
        assert_one_short_line(&stderr, &format!("{bad:?}"));
        assert!(stderr.contains(says), "{bad:?}: {stderr:?}");
        assert!(!dir.path().join("out.csv").exists());
    }
    let args = ["--tolerance", "1e-4", "--derivatives"];
    for out in ["out.csv", "out.json", "out.npy"] {
        succeed(dir.path(), "in.json", out, &args);
    }
    let batch = hermite::io::read_input(
        dir.path().join("in.json").to_str().unwrap(),
        &Default::default(),
    )
    .unwrap();
    let curves = hermite::solve(batch);
    let layout =
        hermite::Layout::new(&curves, &Sampling::Tolerance(1e-4), Derivatives::First).unwrap();
    let (far, _) = hermite::check::polyline_distance(&curves, &layout).unwrap();
    assert!(far <= 1e-4, "{far}");
    let t: Vec<f64> = (0..curves.len())
        .flat_map(|s| {
            layout
                .parameters(&curves, s)
                .map(|(_, t)| t)
                .collect::<Vec<_>>()
        })
        .collect();
    let csv = std::fs::read_to_string(dir.path().join("out.csv")).unwrap();
    let rows: Vec<f64> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(2).unwrap().parse().unwrap())
        .collect();
    assert_eq!(rows, t, "CSV t column");
    let npy = std::fs::read(dir.path().join("out.t.npy")).unwrap();
    let values: Vec<f64> = npy[npy.len() - 8 * t.len()..]
        .chunks(8)
        .map(|b| f64::from_le_bytes(b.try_into().unwrap()))
        .collect();
    assert_eq!(values, t, "OUT.t.npy");
    let json: serde_json::Value = common::parse_json_output(&dir.path().join("out.json"));
    let n: usize = json["splines"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["points"].as_array().unwrap().len())
        .sum();
    assert_eq!(n, t.len(), "JSON samples");
}

// ---- outputs never destroy what is not theirs --------------------------------------------

/// Runs `hermite ARGS...` in `dir`.
fn run_in(dir: &Path, args: &[&str]) -> Output {
    std::fs::create_dir_all("/tmp/xdg").ok();
    Command::new(HERMITE)
        .current_dir(dir)
        .env("XDG_RUNTIME_DIR", "/tmp/xdg")
        .args(args)
        .output()
        .expect("hermite runs")
}

/// The backends to run the command on: the CPU, and the GPU where there is one.
fn backends() -> Vec<&'static str> {
    let mut backends = vec!["cpu"];
    if common::gpu().is_some() {
        backends.push("gpu");
    }
    backends
}

/// Every name in `dir` with what it holds: a link's target, a file's bytes, else its type.
fn snapshot(dir: &Path) -> Vec<(String, String)> {
    listing(dir)
        .into_iter()
        .map(|name| {
            let path = dir.join(&name);
            let meta = std::fs::symlink_metadata(&path).unwrap();
            let what = if meta.is_symlink() {
                format!("-> {}", std::fs::read_link(&path).unwrap().display())
            } else if meta.is_file() {
                format!("{:?}", std::fs::read(&path).unwrap())
            } else {
                format!("{:?}", meta.file_type())
            };
            (name, what)
        })
        .collect()
}

/// Writes NPY input `name.npy` (float64, points of dim 2) with `name.offsets.npy`.
fn npy_input(dir: &Path, name: &str, points: &[f64], offsets: &[u64]) {
    let mut bytes = Vec::new();
    hermite::io::npy::header(&mut bytes, "<f8", &[points.len() / 2, 2]).unwrap();
    hermite::io::npy::write_data(&mut bytes, points).unwrap();
    std::fs::write(dir.join(format!("{name}.npy")), bytes).unwrap();
    let mut bytes = Vec::new();
    hermite::io::npy::write_u64(&mut bytes, offsets).unwrap();
    std::fs::write(dir.join(format!("{name}.offsets.npy")), bytes).unwrap();
}

/// An output that is an input under any name (itself, an NPY sibling, PARAMS or its
/// offsets, a link, a hard link, another path) is refused before anything is written:
/// exit 2, one line naming both, every file as it was and nothing added.
#[cfg(unix)]
#[test]
fn an_output_that_is_an_input_is_refused_before_anything_is_written() {
    let dir = good_dir();
    let d = dir.path();
    std::fs::write(d.join("p.json"), r#"{"at": [[0.5, 1], [0], []]}"#).unwrap();
    npy_input(
        d,
        "in",
        &[0.0, 0.0, 1.0, 2.0, 3.0, 3.0, 5.0, 0.0, 6.0, 1.0],
        &[0, 3],
    );
    let mut bytes = Vec::new();
    hermite::io::npy::write_f64(&mut bytes, &[0.5, 1.0, 2.0]).unwrap();
    std::fs::write(d.join("p.npy"), bytes).unwrap();
    let mut bytes = Vec::new();
    hermite::io::npy::write_u64(&mut bytes, &[0, 1, 3]).unwrap();
    std::fs::write(d.join("p.offsets.npy"), bytes).unwrap();
    std::os::unix::fs::symlink("in.json", d.join("link.json")).unwrap();
    std::fs::hard_link(d.join("in.json"), d.join("hard.json")).unwrap();
    // An output's NPY sibling that is the input.
    std::os::unix::fs::symlink("in.json", d.join("b.offsets.npy")).unwrap();
    std::fs::create_dir(d.join("sub")).unwrap();
    let before = snapshot(d);
    let cases: &[(&[&str], &str)] = &[
        (&["eval", "in.json", "-o", "in.json"], "in.json"),
        (
            &["eval", "in.json", "-o", "in.json", "--format", "svg"],
            "in.json",
        ),
        (&["eval", "in.json", "-o", "./sub/../in.json"], "in.json"),
        (&["eval", "in.npy", "-o", "in.npy"], "in.npy"),
        (
            &["eval", "in.npy", "-o", "in.offsets.npy"],
            "in.offsets.npy",
        ),
        (
            &["eval", "in.json", "--at", "p.json", "-o", "p.json"],
            "p.json",
        ),
        (
            &[
                "eval",
                "in.json",
                "--at",
                "p.npy",
                "-o",
                "p.offsets.npy",
                "--format",
                "csv",
            ],
            "p.offsets.npy",
        ),
        (&["eval", "in.json", "-o", "link.json"], "in.json"),
        (&["eval", "in.json", "-o", "hard.json"], "in.json"),
        (&["eval", "in.json", "-o", "b.npy"], "in.json"),
        (
            &["eval", "hard.json", "-o", "in.json", "--format", "csv"],
            "hard.json",
        ),
    ];
    for backend in backends() {
        for (args, input) in cases {
            let mut args = args.to_vec();
            args.extend(["--backend", backend]);
            let out = run_in(d, &args);
            let stderr = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
            assert_one_short_line(&stderr, &format!("{args:?}"));
            assert!(
                stderr.contains(&format!("is the input {input}")),
                "{args:?}: {stderr}"
            );
            assert_eq!(snapshot(d), before, "{args:?} changed the folder");
        }
    }
    for args in [
        &["render", "in.json", "-o", "in.json"][..],
        &["render", "in.npy", "-o", "in.offsets.npy"],
    ] {
        let out = run_in(d, args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert_one_short_line(&stderr, &format!("{args:?}"));
        assert!(stderr.contains("is the input"), "{args:?}: {stderr}");
        assert_eq!(snapshot(d), before, "{args:?} changed the folder");
    }
}

/// Opens `path` for writing without waiting for a reader (`O_NONBLOCK`), so that a reader
/// still waiting on a FIFO gets its end of file; nothing happens when none waits.
#[cfg(target_os = "linux")]
fn release_reader(path: &Path) {
    use std::os::unix::fs::OpenOptionsExt;
    let _ = std::fs::OpenOptions::new()
        .write(true)
        .custom_flags(0o4000)
        .open(path);
}

/// Runs `args` with `-o FIFO`, a thread reading the FIFO meanwhile; returns what it read.
/// A hard link to the FIFO lets the reader go even if the run replaced the FIFO's name.
#[cfg(target_os = "linux")]
fn through_fifo(dir: &Path, fifo: &str, args: &[&str]) -> Vec<u8> {
    let path = dir.join(fifo);
    let status = Command::new("mkfifo").arg(&path).status().unwrap();
    assert!(status.success(), "mkfifo");
    let spare = dir.join(format!("{fifo}.spare"));
    std::fs::hard_link(&path, &spare).unwrap();
    let reader = std::thread::spawn({
        let path = path.clone();
        move || std::fs::read(path).unwrap()
    });
    let mut all = args.to_vec();
    all.extend(["-o", fifo]);
    let out = run_in(dir, &all);
    release_reader(&spare);
    let got = reader.join().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{all:?}: {stderr}");
    use std::os::unix::fs::FileTypeExt;
    let kind = std::fs::symlink_metadata(&path).unwrap().file_type();
    assert!(kind.is_fifo(), "{all:?}: the FIFO was replaced by {kind:?}");
    std::fs::remove_file(&path).unwrap();
    std::fs::remove_file(&spare).unwrap();
    got
}

/// Outputs that are not regular files are written, not replaced: a character device made
/// by mknod (as /dev/null), a link to it, a FIFO with a reader (which reads exactly what a
/// file gets), and /dev/fd/1 (a pipe, or a regular file opened for appending, which keeps
/// what it held). No temporary file is left beside them.
#[cfg(target_os = "linux")]
#[test]
fn outputs_that_are_not_regular_files_are_written_not_replaced() {
    use std::os::unix::fs::FileTypeExt;
    let dir = good_dir();
    let d = dir.path();
    let made = Command::new("mknod")
        .arg(d.join("null"))
        .args(["c", "1", "3"])
        .status()
        .unwrap();
    assert!(made.success(), "mknod (the tests run as root)");
    std::os::unix::fs::symlink("null", d.join("null-link")).unwrap();
    for backend in backends() {
        let common_args = ["eval", "in.json", "--backend", backend, "--samples", "3"];
        for format in ["csv", "json", "npy"] {
            let want_name = format!("want.{format}");
            let mut args = common_args.to_vec();
            args.extend(["--format", format, "-o", want_name.as_str()]);
            let out = run_in(d, &args);
            assert_eq!(out.status.code(), Some(0), "{args:?}");
            let want = std::fs::read(d.join(&want_name)).unwrap();
            for node in ["null", "null-link"] {
                let mut args = common_args.to_vec();
                args.extend(["--format", format, "-o", node]);
                let out = run_in(d, &args);
                let stderr = String::from_utf8_lossy(&out.stderr);
                assert_eq!(out.status.code(), Some(0), "{args:?}: {stderr}");
                let kind = std::fs::metadata(d.join("null")).unwrap().file_type();
                assert!(
                    kind.is_char_device(),
                    "{args:?}: the device became {kind:?}"
                );
                let link = std::fs::symlink_metadata(d.join("null-link")).unwrap();
                assert!(link.is_symlink(), "{args:?}: the link was replaced");
                if format == "npy" {
                    std::fs::remove_file(d.join(format!("{node}.offsets.npy"))).unwrap();
                }
            }
            let mut args = common_args.to_vec();
            args.extend(["--format", format]);
            let got = through_fifo(d, "fifo", &args);
            assert!(
                got == want,
                "{backend} {format}: the FIFO's reader got other bytes"
            );
            if format == "npy" {
                let sibling = std::fs::read(d.join("fifo.offsets.npy")).unwrap();
                assert_eq!(sibling, std::fs::read(d.join("want.offsets.npy")).unwrap());
                std::fs::remove_file(d.join("fifo.offsets.npy")).unwrap();
            }
            if format != "npy" {
                let mut args = common_args.to_vec();
                args.extend(["--format", format, "-o", "/dev/fd/1"]);
                let out = run_in(d, &args);
                assert_eq!(out.status.code(), Some(0), "{args:?}");
                assert!(
                    out.stdout == want,
                    "{backend} {format}: /dev/fd/1 on a pipe"
                );
                let file = d.join("stdout.txt");
                std::fs::write(&file, "kept\n").unwrap();
                let stdout = std::fs::OpenOptions::new()
                    .append(true)
                    .open(&file)
                    .unwrap();
                let out = Command::new(HERMITE)
                    .current_dir(d)
                    .env("XDG_RUNTIME_DIR", "/tmp/xdg")
                    .args(&args)
                    .stdout(stdout)
                    .output()
                    .unwrap();
                assert_eq!(out.status.code(), Some(0), "{args:?}");
                let mut expected = b"kept\n".to_vec();
                expected.extend(&want);
                assert!(
                    std::fs::read(&file).unwrap() == expected,
                    "{backend} {format}: /dev/fd/1 on a file opened for appending"
                );
                std::fs::remove_file(&file).unwrap();
            }
        }
        std::fs::remove_file(d.join("want.offsets.npy")).unwrap();
        for format in ["csv", "json", "npy"] {
            std::fs::remove_file(d.join(format!("want.{format}"))).unwrap();
        }
        assert_eq!(listing(d), ["in.json", "null", "null-link"], "{backend}");
    }
    if backends().contains(&"gpu") {
        let png = through_fifo(d, "fifo", &["render", "in.json", "--size", "64x48"]);
        assert!(png.starts_with(b"\x89PNG\r\n"), "render into a FIFO");
        let out = run_in(d, &["render", "in.json", "--size", "64x48", "-o", "null"]);
        assert_eq!(out.status.code(), Some(0));
        let kind = std::fs::metadata(d.join("null")).unwrap().file_type();
        assert!(kind.is_char_device(), "render replaced the device");
    }
    assert_eq!(listing(d), ["in.json", "null", "null-link"]);
}

/// Replacing a regular file keeps its permission bits (OUT and its NPY siblings); a
/// symbolic link at OUT is replaced, not followed (its target keeps its bytes); a hard
/// link at OUT is replaced by a new file, the other names keeping the old bytes.
#[cfg(unix)]
#[test]
fn replacing_keeps_the_mode_and_replaces_links_without_following_them() {
    use std::os::unix::fs::PermissionsExt;
    let mode = |p: &Path| std::fs::metadata(p).unwrap().permissions().mode() & 0o7777;
    for backend in backends() {
        for format in ["csv", "json", "npy"] {
            let dir = good_dir();
            let d = dir.path();
            let out = format!("out.{format}");
            let args = ["--backend", backend, "--samples", "2"];
            std::fs::write(d.join(&out), "old").unwrap();
            std::fs::set_permissions(d.join(&out), PermissionsExt::from_mode(0o664)).unwrap();
            if format == "npy" {
                std::fs::write(d.join("out.offsets.npy"), "old").unwrap();
                let sibling = PermissionsExt::from_mode(0o640);
                std::fs::set_permissions(d.join("out.offsets.npy"), sibling).unwrap();
            }
            let run = run_in(
                d,
                &[&["eval", "in.json", "-o", out.as_str()][..], &args].concat(),
            );
            assert_eq!(run.status.code(), Some(0), "{backend} {format}");
            assert_eq!(mode(&d.join(&out)), 0o664, "{backend} {format}");
            assert_ne!(std::fs::read(d.join(&out)).unwrap(), b"old");
            if format == "npy" {
                assert_eq!(mode(&d.join("out.offsets.npy")), 0o640, "{backend}");
            }
            std::fs::write(d.join("target"), "precious").unwrap();
            let link = format!("link.{format}");
            std::os::unix::fs::symlink("target", d.join(&link)).unwrap();
            let run = run_in(
                d,
                &[&["eval", "in.json", "-o", link.as_str()][..], &args].concat(),
            );
            assert_eq!(run.status.code(), Some(0), "{backend} {format}");
            assert_eq!(
                std::fs::read_to_string(d.join("target")).unwrap(),
                "precious"
            );
            let meta = std::fs::symlink_metadata(d.join(&link)).unwrap();
            assert!(
                meta.is_file(),
                "{backend} {format}: the link is replaced by the file"
            );
            assert_eq!(
                std::fs::read(d.join(&link)).unwrap(),
                std::fs::read(d.join(&out)).unwrap()
            );
            let hard = format!("hard.{format}");
            std::fs::hard_link(d.join("target"), d.join(&hard)).unwrap();
            let run = run_in(
                d,
                &[&["eval", "in.json", "-o", hard.as_str()][..], &args].concat(),
            );
            assert_eq!(run.status.code(), Some(0), "{backend} {format}");
            assert_eq!(
                std::fs::read_to_string(d.join("target")).unwrap(),
                "precious"
            );
            assert_eq!(
                std::fs::read(d.join(&hard)).unwrap(),
                std::fs::read(d.join(&out)).unwrap()
            );
        }
    }
}

// ---- output that is what it says ---------------------------------------------------------

/// A natural spline of 4 points in the plane.
const NATURAL_4: &str = r#"{"splines": [{"points": [[0, 0], [1, 2], [3, 3], [6, 3]]}]}"#;

/// The fields of the CSV rows of `path` after the header.
fn csv_rows(path: &Path) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines()
        .skip(1)
        .map(|l| l.split(',').map(str::to_owned).collect())
        .collect()
}

/// Values past the float's range, far outside the knots, are `null` in JSON (read by a
/// strict parser) on both backends and precisions, and `inf`/`-inf` in CSV; NaN (under
/// `--extrapolate nan`) is `null` in JSON and `nan` in CSV, as NumPy and Python read them.
#[test]
fn non_finite_values_are_null_in_json_and_inf_or_nan_in_csv() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("in.json"), NATURAL_4).unwrap();
    // f32 overflows near 1e30 (the value grows as t^3), f64 near 1e200.
    std::fs::write(d.join("p32.json"), r#"{"at": [[1e30, 0.5, -1e30]]}"#).unwrap();
    std::fs::write(d.join("p64.json"), r#"{"at": [[1e200, 0.5, -1e200]]}"#).unwrap();
    let mut runs = vec![("cpu", "f32", "p32.json"), ("cpu", "f64", "p64.json")];
    if backends().contains(&"gpu") {
        runs.push(("gpu", "f32", "p32.json"));
    }
    let mut far_csv = Vec::new();
    for (backend, precision, params) in runs {
        let what = format!("{backend} {precision}");
        for extrapolate in ["extend", "nan"] {
            let base = [
                "eval",
                "in.json",
                "--at",
                params,
                "--extrapolate",
                extrapolate,
                "--backend",
                backend,
                "--precision",
                precision,
                "--derivatives",
                "2",
            ];
            let run = run_in(d, &[&base[..], &["-o", "out.json"]].concat());
            assert_eq!(run.status.code(), Some(0), "{what}");
            let v = common::parse_json_output(&d.join("out.json"));
            let spline = &v["splines"][0];
            for key in ["points", "derivatives", "second_derivatives"] {
                let rows = spline[key].as_array().unwrap();
                for far in [0, 2] {
                    let row = rows[far].as_array().unwrap();
                    if key == "points" || extrapolate == "nan" {
                        assert!(row.iter().all(|x| x.is_null()), "{what} {key}: {row:?}");
                    }
                }
                let middle = rows[1].as_array().unwrap();
                assert!(
                    middle.iter().all(|x| x.is_number()),
                    "{what} {key}: {middle:?}"
                );
            }
            let run = run_in(d, &[&base[..], &["-o", "out.csv"]].concat());
            assert_eq!(run.status.code(), Some(0), "{what}");
            let rows = csv_rows(&d.join("out.csv"));
            for far in [0, 2] {
                let fields = &rows[far][3..];
                for f in fields {
                    let x: f64 = f.parse().unwrap_or_else(|_| panic!("{what}: {f:?}"));
                    assert!(x.is_finite() || ["inf", "-inf", "nan"].contains(&f.as_str()));
                }
                let allowed: &[&str] = match (extrapolate, precision) {
                    ("nan", _) => &["nan"],
                    (_, "f32") => &["inf", "-inf"],
                    _ => &["inf", "-inf", "nan"],
                };
                for position in &fields[..2] {
                    assert!(allowed.contains(&position.as_str()), "{what}: {fields:?}");
                }
            }
            if extrapolate == "extend" && precision == "f32" {
                far_csv.push((
                    what.clone(),
                    [rows[0][3..5].to_vec(), rows[2][3..5].to_vec()],
                ));
            }
        }
    }
    // The GPU overflows to the same infinities as the CPU.
    for (what, far) in &far_csv {
        assert_eq!(far, &far_csv[0].1, "{what} against {}", far_csv[0].0);
    }
}

/// Far outside the knots (t = 5e12, where the weights of the Hermite form overflow f32
/// but the value, about -2.5e37, does not) the GPU writes the value the CPU does.
#[test]
fn gpu_extrapolates_far_without_overflowing_before_the_value() {
    if !backends().contains(&"gpu") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("in.json"), NATURAL_4).unwrap();
    std::fs::write(d.join("p.json"), r#"{"at": [[5e12, -5e12, 1e12, -3e12]]}"#).unwrap();
    let mut values = Vec::new();
    for backend in ["cpu", "gpu"] {
        let args = [
            "eval",
            "in.json",
            "--at",
            "p.json",
            "--backend",
            backend,
            "-o",
            "out.json",
        ];
        let run = run_in(d, &args);
        assert_eq!(run.status.code(), Some(0), "{backend}");
        let v = common::parse_json_output(&d.join("out.json"));
        let rows: Vec<Option<f64>> = v["splines"][0]["points"]
            .as_array()
            .unwrap()
            .iter()
            .flat_map(|r| r.as_array().unwrap().iter().map(serde_json::Value::as_f64))
            .collect();
        values.push(rows);
    }
    assert!(
        values[0][0].is_some(),
        "the CPU's value at 5e12 fits f32: {:?}",
        values[0]
    );
    for (cpu, gpu) in values[0].iter().zip(&values[1]) {
        if let Some(cpu) = cpu {
            let gpu = gpu.unwrap_or_else(|| panic!("gpu null where the cpu has {cpu:e}"));
            assert!(
                (gpu - cpu).abs() <= 1e-5 * cpu.abs(),
                "gpu {gpu:e}, cpu {cpu:e}"
            );
        }
    }
}

// ---- errors -------------------------------------------------------------------------------

/// A NaN in `--at` NPY parameters names the spline, as an infinite one does; an end pair
/// of one condition says "1 condition".
#[test]
fn nan_parameters_name_the_spline_and_one_condition_is_singular() {
    let dir = good_dir();
    let d = dir.path();
    for (value, says) in [(f64::NAN, "NaN"), (f64::INFINITY, "inf")] {
        let mut bytes = Vec::new();
        hermite::io::npy::write_f64(&mut bytes, &[0.5, 1.0, 2.0, value]).unwrap();
        std::fs::write(d.join("p.npy"), bytes).unwrap();
        let mut bytes = Vec::new();
        hermite::io::npy::write_u64(&mut bytes, &[0, 1, 3]).unwrap();
        std::fs::write(d.join("p.offsets.npy"), bytes).unwrap();
        for backend in backends() {
            let args = [
                "eval",
                "in.json",
                "--at",
                "p.npy",
                "--backend",
                backend,
                "-o",
                "o.csv",
            ];
            let out = run_in(d, &args);
            let stderr = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{stderr}");
            assert_one_short_line(&stderr, says);
            assert!(
                stderr.contains(&format!(
                    "p.npy: spline 2: parameter 0 is not finite ({says})"
                )),
                "{stderr}"
            );
            assert!(!d.join("o.csv").exists());
        }
    }
    std::fs::write(
        d.join("one.json"),
        r#"{"splines":[{"points":[[0],[1],[2]],"end":["natural"]}]}"#,
    )
    .unwrap();
    let out = eval(d, "one.json", "o.csv", &[]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert_one_short_line(&stderr, "one condition");
    assert!(stderr.contains("not 1 condition"), "{stderr}");
    assert!(!stderr.contains("conditions"), "{stderr}");
}

/// The tolerance too fine for any segment is refused on the GPU as on the CPU, in one
/// short line with the number in its shortest form.
#[test]
fn too_fine_a_tolerance_is_one_short_line_on_both_backends() {
    let dir = good_dir();
    for backend in backends() {
        for t in ["1e-300", "5e-324"] {
            let args = [
                "eval",
                "in.json",
                "--tolerance",
                t,
                "--backend",
                backend,
                "-o",
                "o.csv",
            ];
            let out = run_in(dir.path(), &args);
            let stderr = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{backend} {t}: {stderr}");
            assert_one_short_line(&stderr, &format!("{backend} {t}"));
            assert!(
                stderr.contains(&format!("needs more than 65536 samples for tolerance {t}")),
                "{backend} {t}: {stderr}"
            );
            assert_eq!(listing(dir.path()), ["in.json"]);
        }
    }
}

/// On a CPU adapter, `render --samples` past what it draws is refused with advice that
/// render takes (--samples, --tolerance), not `eval`'s `--backend cpu`.
#[test]
fn render_advice_on_a_cpu_adapter_names_render_options() {
    let Some(gpu) = common::gpu() else { return };
    if gpu.info().device_type != wgpu::DeviceType::Cpu {
        eprintln!("NOT TESTED: {} is not a CPU adapter", gpu.info().name);
        return;
    }
    let dir = good_dir();
    let args = ["render", "in.json", "--samples", "70000", "-o", "o.png"];
    let out = run_in(dir.path(), &args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert_one_short_line(&stderr, "render --samples 70000");
    assert!(stderr.contains("--samples 65000 or fewer"), "{stderr}");
    assert!(!stderr.contains("--backend"), "{stderr}");
    assert_eq!(listing(dir.path()), ["in.json"]);
}
