//! Progress and pipes through the binary (DESIGN.md §3, Progress): progress shows on
//! standard error when asked for or when it is a terminal, never in a pipe, never with
//! `--quiet`, and never changes what is written; a reader that closes standard output early
//! ends the run quietly.

use std::io::Read;
use std::path::Path;
use std::process::{Command, Output, Stdio};

mod common;

use common::random;

const HERMITE: &str = env!("CARGO_BIN_EXE_hermite");

/// What a drawn bar always holds: its unit and the time left.
const BAR: [&str; 2] = ["samples,", " left"];

/// A folder with `in.json`: 2 000 natural 2-D splines of 16 points (30 000 segments).
fn folder() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let batch = random::uniform(2, 2_000, 16, 3);
    std::fs::write(
        dir.path().join("in.json"),
        common::input_json(&batch, |_| Some("uniform")),
    )
    .unwrap();
    dir
}

/// `hermite ARGS` in `dir`, standard output and error piped.
fn hermite(dir: &Path, args: &[&str]) -> Output {
    Command::new(HERMITE)
        .current_dir(dir)
        .args(args)
        .output()
        .expect("hermite runs")
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// The bytes of a file in `dir`.
fn bytes(dir: &Path, name: &str) -> Vec<u8> {
    std::fs::read(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"))
}

#[test]
fn forced_progress_shows_on_standard_error_and_changes_no_output() {
    let dir = folder();
    let d = dir.path();
    let eval = ["eval", "in.json", "--backend", "cpu", "--samples", "32"];
    let run = |extra: &[&str]| {
        let out = hermite(d, &[&eval[..], extra].concat());
        assert!(out.status.success(), "{extra:?}: {}", stderr(&out));
        out
    };
    let shown = run(&["-o", "shown.npy", "--progress", "always"]);
    let never = run(&["-o", "never.npy", "--progress", "never"]);
    let piped = run(&["-o", "piped.npy"]);
    let text = stderr(&shown);
    for part in BAR {
        assert!(
            text.contains(part),
            "no {part:?} in the forced progress: {text:?}"
        );
    }
    // 2 000 splines of 15 segments at 32 samples, and each one's final knot.
    assert!(text.contains("962,000 samples"), "{text:?}");
    for (what, out) in [("--progress never", &never), ("a pipe", &piped)] {
        let text = stderr(out);
        assert!(
            !text.contains('\r') && !text.contains('\x1b') && !text.contains(" left"),
            "progress drawn with {what}: {text:?}"
        );
        // The closing summary line, and nothing else.
        assert_eq!(text.lines().count(), 1, "{what}: {text:?}");
    }
    for name in ["", ".offsets"] {
        let main = bytes(d, &format!("shown{name}.npy"));
        assert_eq!(
            main,
            bytes(d, &format!("never{name}.npy")),
            "shown{name}.npy"
        );
        assert_eq!(
            main,
            bytes(d, &format!("piped{name}.npy")),
            "shown{name}.npy"
        );
    }
    // Samples on standard output are the same bytes with progress on standard error.
    let csv = |progress: &str| {
        let out = hermite(d, &[&eval[..], &["--progress", progress]].concat());
        assert!(out.status.success(), "{}", stderr(&out));
        let text = stderr(&out);
        (out.stdout, text)
    };
    let (with, drawn) = csv("always");
    let (without, quiet) = csv("never");
    assert!(drawn.contains(" left"), "{drawn:?}");
    assert!(quiet.is_empty(), "{quiet:?}");
    assert!(
        with.len() > 1_000_000 && with == without,
        "CSV differs with progress"
    );
}

#[test]
fn quiet_runs_print_nothing() {
    let dir = folder();
    let d = dir.path();
    for args in [
        &[
            "--quiet",
            "eval",
            "in.json",
            "--backend",
            "cpu",
            "-o",
            "a.csv",
        ][..],
        &[
            "eval",
            "in.json",
            "--backend",
            "cpu",
            "-o",
            "b.json",
            "--quiet",
        ],
        &[
            "eval",
            "in.json",
            "--backend",
            "cpu",
            "-o",
            "c.npy",
            "--quiet",
            "--progress",
            "always",
        ],
    ] {
        let out = hermite(d, args);
        assert!(out.status.success(), "{args:?}: {}", stderr(&out));
        assert!(out.stderr.is_empty(), "{args:?}: {}", stderr(&out));
    }
    assert!(bytes(d, "a.csv").len() > 100_000);
}

/// Under a real pseudo-terminal (`script`, from util-linux, in Debian's essential
/// `bsdutils`), standard error is a terminal: progress shows without being asked for, and
/// the file is the one a pipe gets.
#[test]
fn progress_shows_on_a_terminal() {
    let dir = folder();
    let d = dir.path();
    let terminal = on_a_terminal(
        d,
        &format!("{HERMITE} eval in.json --backend cpu --samples 32 -o tty.npy"),
    );
    for part in BAR {
        assert!(
            terminal.contains(part),
            "no {part:?} on the terminal: {terminal:?}"
        );
    }
    let piped = hermite(
        d,
        &[
            "eval",
            "in.json",
            "--backend",
            "cpu",
            "--samples",
            "32",
            "-o",
            "pipe.npy",
        ],
    );
    assert!(piped.status.success(), "{}", stderr(&piped));
    assert_eq!(bytes(d, "tty.npy"), bytes(d, "pipe.npy"));
    assert_eq!(bytes(d, "tty.offsets.npy"), bytes(d, "pipe.offsets.npy"));
    // Samples redirected to a file show progress; samples piped to a reader that shares the
    // terminal (`head`, `less`) show none, and the closed pipe prints nothing either.
    let eval = format!("{HERMITE} eval in.json --backend cpu --samples 64");
    let shown = on_a_terminal(d, &format!("{eval} > out.csv"));
    assert!(shown.contains(" left"), "{shown:?}");
    let piped = on_a_terminal(d, &format!("{eval} | head -c 100 > head.csv"));
    assert!(piped.trim().is_empty(), "{piped:?}");
    assert_eq!(bytes(d, "head.csv"), bytes(d, "out.csv")[..100]);
}

/// What `command` (a shell command line) writes to the pseudo-terminal it runs on.
fn on_a_terminal(dir: &Path, command: &str) -> String {
    let out = Command::new("script")
        .current_dir(dir)
        .args(["-q", "-e", "-c", command, "/dev/null"])
        .stdin(Stdio::null())
        .output()
        .expect("script (util-linux) runs");
    let terminal = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "{command}: {terminal}{}",
        stderr(&out)
    );
    terminal
}

/// `hermite eval in.json | head -c 100`: the reader closes the pipe after a little; the run
/// ends as `cat` would, by SIGPIPE (status 141 in a shell) or done, and says nothing.
#[test]
fn a_closed_pipe_ends_the_run_quietly() {
    use std::os::unix::process::ExitStatusExt;
    let dir = folder();
    for format in ["csv", "json"] {
        let mut child = Command::new(HERMITE)
            .current_dir(dir.path())
            .args(["eval", "in.json", "--backend", "cpu", "--samples", "64"])
            .args(["--format", format])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("hermite runs");
        let mut start = [0u8; 100];
        child
            .stdout
            .take()
            .expect("piped")
            .read_exact(&mut start)
            .expect("the first bytes");
        // The pipe's reading end is closed here, with about 50 MB still to come.
        let out = child.wait_with_output().expect("hermite ends");
        let quiet = out.status.signal() == Some(13) || matches!(out.status.code(), Some(0 | 141));
        assert!(quiet, "{format}: {:?}: {}", out.status, stderr(&out));
        assert!(out.stderr.is_empty(), "{format}: {}", stderr(&out));
        assert!(
            std::fs::read_dir(dir.path()).unwrap().count() == 1,
            "{format}: files left beside the input"
        );
    }
}
