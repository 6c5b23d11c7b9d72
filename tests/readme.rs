//! Every command in README.md runs as written: each ```sh block, in order, through
//! `bash -e -o pipefail` in one temporary folder (with a copy of `docs/curves.json`), the
//! built `hermite` first on `PATH`. A block whose command fails fails this test. (```text
//! blocks are output, or commands that are not `hermite`'s: installing, benchmarks of
//! minutes; the Rust blocks run as doc tests.)

use std::path::Path;
use std::process::Command;

mod common;

const README: &str = include_str!("../README.md");

/// The ```sh blocks of `text`, each with the line it starts on.
fn sh_blocks(text: &str) -> Vec<(usize, String)> {
    let mut blocks = Vec::new();
    let mut open: Option<(usize, String)> = None;
    for (n, line) in text.lines().enumerate() {
        match &mut open {
            None if line.trim_end() == "```sh" => open = Some((n + 1, String::new())),
            None => {}
            Some(_) if line.trim_end() == "```" => blocks.push(open.take().unwrap()),
            Some((_, body)) => {
                body.push_str(line);
                body.push('\n');
            }
        }
    }
    assert!(open.is_none(), "README.md: a ```sh block is not closed");
    blocks
}

#[test]
fn the_readme_is_short_and_its_commands_are_hermite() {
    let lines = README.lines().count();
    assert!(lines <= 300, "README.md has {lines} lines; keep it to 300");
    let blocks = sh_blocks(README);
    assert!(blocks.len() >= 3, "README.md: {} sh blocks", blocks.len());
    for (line, body) in &blocks {
        assert!(
            body.lines().any(|l| l.trim_start().starts_with("hermite ")),
            "README.md line {line}: a sh block with no hermite command"
        );
    }
}

#[test]
fn every_readme_command_runs() {
    // The tour draws and checks on the GPU; without an adapter this skips loudly (and fails
    // under HERMITE_REQUIRE_GPU=1, as CI sets).
    if common::gpu().is_none() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("docs")).unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    std::fs::copy(
        root.join("docs/curves.json"),
        dir.path().join("docs/curves.json"),
    )
    .unwrap();
    let bin = Path::new(env!("CARGO_BIN_EXE_hermite")).parent().unwrap();
    let path = std::env::join_paths(std::iter::once(bin.to_path_buf()).chain(
        std::env::split_paths(&std::env::var_os("PATH").unwrap_or_default()),
    ))
    .unwrap();
    for (line, body) in sh_blocks(README) {
        let out = Command::new("bash")
            .args(["-e", "-o", "pipefail", "-c", &body])
            .current_dir(dir.path())
            .env("PATH", &path)
            .output()
            .expect("bash runs");
        assert!(
            out.status.success(),
            "README.md line {line}: {:?}\n{body}\nstdout:\n{}\nstderr:\n{}",
            out.status,
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        eprintln!("README.md line {line}: ran");
    }
}
