//! GPU faults come back as errors, not panics or hangs: a validation error, a wait past
//! its bound, and no adapter at all (on the command line: `--backend gpu` fails with a
//! one-line hint, `--backend auto` falls back to the CPU).

mod common;

use std::sync::mpsc;
use std::time::{Duration, Instant};

use common::random::{mixed, uniform};
use hermite::gpu::Gpu;
use hermite::{Derivatives, Error, Sampling, solve};

use common::assert_matches_reference;

/// Evaluates a small mixed batch and checks it against the reference.
fn evaluates_correctly(gpu: &Gpu, what: &str) {
    let curves = solve(mixed(3, 30, 9));
    let samples = gpu
        .evaluate(&curves, &Sampling::PerSegment(7), Derivatives::First)
        .unwrap_or_else(|e| panic!("{what}: {e}"));
    assert_matches_reference(&curves, &samples, what);
}

#[test]
fn validation_error_is_an_error_and_the_gpu_stays_usable() {
    let Some(gpu) = common::gpu() else { return };
    evaluates_correctly(&gpu, "before the fault");
    for attempt in 0..2 {
        match gpu.inject_validation_error() {
            Err(e @ Error::Gpu { .. }) => {
                let Error::Gpu { message: m, source } = &e else {
                    unreachable!()
                };
                assert!(!m.trim().is_empty(), "empty message");
                assert!(!m.contains('\n'), "a message of several lines: {m:?}");
                assert!(source.is_some(), "wgpu's error is kept as the source");
                let wgpu = std::error::Error::source(&e).expect("a source").to_string();
                let first = wgpu.lines().next().unwrap_or_default().trim();
                assert!(
                    m.contains(first),
                    "the message includes wgpu's: {m:?} / {wgpu:?}"
                );
                let shown = e.to_string();
                assert!(
                    shown.starts_with("GPU: ") && !shown.contains('\n'),
                    "{shown:?}"
                );
                eprintln!("injected fault {attempt}: {shown}");
            }
            other => panic!("attempt {attempt}: expected Err(Error::Gpu(..)), got {other:?}"),
        }
        evaluates_correctly(
            &gpu,
            &format!("the same Gpu after injected fault {attempt}"),
        );
    }
}

/// A wait bound of one nanosecond on a batch that takes lavapipe tens of milliseconds:
/// `evaluate` returns `Error::Gpu` naming the bound, without panicking or hanging; a
/// fresh `Gpu`, and the same one with its bound restored, evaluate fine afterwards.
///
/// The batch fits one chunk (34 000 splines × 15 segments × 64 samples + 1 each = 32.7 M
/// f32, 125 MiB, under lavapipe's 128 MiB binding), so the wait follows its submission at
/// once; with two chunks the CPU's packing and copying can outlast the device's work and
/// the 1 ns wait may then succeed. Up to three tries allow for a device that is quick.
#[test]
fn wait_past_its_bound_is_an_error_not_a_hang() {
    let Some(gpu) = common::gpu() else { return };
    let mut gpu = common::bounded(&gpu, Duration::from_nanos(1));
    let curves = std::sync::Arc::new(solve(uniform(1, 34_000, 16, 5)));
    let mut outcomes = Vec::new();
    for attempt in 0..3 {
        let (tx, rx) = mpsc::channel();
        let started = Instant::now();
        let c = std::sync::Arc::clone(&curves);
        let worker = std::thread::spawn(move || {
            let r = gpu
                .evaluate(&c, &Sampling::PerSegment(64), Derivatives::First)
                .map(|s| s.len());
            let _ = tx.send(r);
            gpu
        });
        let result = rx
            .recv_timeout(Duration::from_secs(120))
            .expect("evaluate with a 1 ns wait bound hung for 2 minutes");
        gpu = worker.join().expect("no panic");
        match result {
            Err(e @ Error::Gpu { .. }) => {
                let m = e.to_string();
                assert!(m.contains("did not finish within"), "{m}");
                assert!(m.contains("1ns"), "the message names the bound: {m}");
                assert!(!m.contains('\n'), "{m:?}");
                eprintln!(
                    "bounded wait, attempt {attempt}: {m} after {:.3} s",
                    started.elapsed().as_secs_f64()
                );
                outcomes.clear();
                break;
            }
            Ok(n) => outcomes.push(format!("attempt {attempt}: Ok({n} samples)")),
            Err(e) => panic!("expected Err(Error::Gpu(..)) past a 1 ns bound, got {e:?}"),
        }
    }
    assert!(
        outcomes.is_empty(),
        "a 1 ns wait bound never expired: {outcomes:?}"
    );
    // A fresh device evaluates fine.
    let fresh = Gpu::new().expect("a fresh Gpu after the timeout");
    evaluates_correctly(&fresh, "a fresh Gpu after a timed-out wait");
    // The timed-out one's device, given the default bound back, evaluates fine too.
    let gpu = common::bounded(&gpu, hermite::gpu::DEFAULT_WAIT_BOUND);
    evaluates_correctly(&gpu, "the timed-out Gpu with its default bound back");
}

/// A small JSON input for the command-line tests.
fn input(dir: &std::path::Path) -> std::path::PathBuf {
    let path = dir.join("input.json");
    common::write_input(&path, &mixed(2, 12, 77), common::mixed_knots);
    path
}

/// No adapter matches: `--backend gpu` fails with one line naming the Vulkan driver to
/// install, and writes no output file. (Needs no GPU.)
#[test]
fn backend_gpu_without_an_adapter_fails_with_one_line() {
    let dir = common::temp_dir();
    let input = input(dir.path());
    let out = dir.path().join("out.csv");
    let o = common::hermite(
        &[
            "eval",
            input.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--backend",
            "gpu",
        ],
        &[("WGPU_ADAPTER_NAME", "no-such-adapter")],
    );
    let lines = common::stderr_lines(&o);
    assert!(!o.status.success(), "exit status {}", o.status);
    assert_eq!(lines.len(), 1, "stderr: {lines:#?}");
    assert!(lines[0].contains("mesa-vulkan-drivers"), "{}", lines[0]);
    assert!(
        lines[0].contains("no-such-adapter"),
        "names the filter: {}",
        lines[0]
    );
    assert!(!out.exists(), "an output file was written");
    assert!(o.stdout.is_empty());
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .filter(|n| n != "input.json")
        .collect();
    assert!(leftovers.is_empty(), "files left behind: {leftovers:?}");
}

/// No adapter matches: `--backend auto` evaluates on the CPU after a one-line notice, and
/// its output is the `--backend cpu` output. (Needs no GPU.)
#[test]
fn backend_auto_without_an_adapter_falls_back_to_the_cpu() {
    let dir = common::temp_dir();
    let input = input(dir.path());
    let input = input.to_str().unwrap();
    let no_adapter = [("WGPU_ADAPTER_NAME", "no-such-adapter")];
    // To standard output: the notice is the only line on standard error.
    let auto = common::hermite(
        &["eval", input, "--backend", "auto", "--samples", "5"],
        &no_adapter,
    );
    common::assert_success(&auto, "--backend auto without an adapter");
    let lines = common::stderr_lines(&auto);
    assert_eq!(lines.len(), 1, "stderr: {lines:#?}");
    assert!(
        lines[0].contains("CPU"),
        "the notice says where it evaluates: {}",
        lines[0]
    );
    let cpu = common::hermite(&["eval", input, "--backend", "cpu", "--samples", "5"], &[]);
    common::assert_success(&cpu, "--backend cpu");
    assert!(!auto.stdout.is_empty());
    assert!(
        auto.stdout == cpu.stdout,
        "--backend auto (fallen back) differs from --backend cpu"
    );
    // To a file: the notice, then the usual summary naming the CPU.
    let out = dir.path().join("auto.csv");
    let o = common::hermite(
        &[
            "eval",
            input,
            "-o",
            out.to_str().unwrap(),
            "--backend",
            "auto",
            "--samples",
            "5",
        ],
        &no_adapter,
    );
    common::assert_success(&o, "--backend auto -o auto.csv");
    let lines = common::stderr_lines(&o);
    assert_eq!(lines.len(), 2, "stderr: {lines:#?}");
    assert!(lines[0].contains("CPU"), "{}", lines[0]);
    assert!(lines[1].contains(" on cpu "), "{}", lines[1]);
    assert_eq!(std::fs::read(&out).unwrap(), cpu.stdout);
}

/// An interrupted run (SIGINT while writing) removes its half-written temporary file,
/// leaves no output and exits 130.
#[test]
fn interrupted_run_leaves_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("in.csv");
    let mut text = String::from("spline,x,y\n");
    for s in 0..400 {
        for i in 0..16 {
            text.push_str(&format!("{s},{i},{}\n", (i * s) % 7));
        }
    }
    std::fs::write(&input, text).unwrap();
    let out = dir.path().join("out.csv");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_hermite"))
        .args(["eval", input.to_str().unwrap(), "-o", out.to_str().unwrap()])
        .args(["--samples", "20000", "--backend", "cpu"])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until the temporary file exists, then interrupt.
    let started = Instant::now();
    let temp = || {
        std::fs::read_dir(dir.path())
            .unwrap()
            .filter_map(|e| e.ok())
            .any(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
    };
    while !temp() {
        assert!(
            started.elapsed() < Duration::from_secs(20),
            "no temporary file appeared"
        );
        assert!(
            child.try_wait().unwrap().is_none(),
            "finished before it could be interrupted"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    let kill = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let output = child.wait_with_output().unwrap();
    assert_eq!(output.status.code(), Some(130), "{output:?}");
    let left: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name())
        .filter(|n| n != "in.csv")
        .collect();
    assert!(left.is_empty(), "left behind: {left:?}");
}

/// `--backend auto` takes a hardware GPU when there is one and the CPU otherwise: a
/// software adapter such as lavapipe runs on the same cores, more slowly than the CPU path.
/// (In CI, where lavapipe is the only adapter, this sees auto choose the CPU over it.)
#[test]
fn backend_auto_takes_a_hardware_gpu_or_the_cpu() {
    let options = hermite::gpu::GpuOptions::from_env().unwrap();
    let (adapters, _) = options.adapter().list();
    let hardware = adapters.iter().find(|a| hermite::gpu::is_hardware(a));
    if std::env::var("HERMITE_REQUIRE_GPU").is_ok_and(|v| v == "1") {
        assert!(
            !adapters.is_empty(),
            "HERMITE_REQUIRE_GPU=1 but no adapter at all"
        );
    }
    let dir = common::temp_dir();
    let input = input(dir.path());
    let out = dir.path().join("auto.csv");
    let o = common::hermite(
        &[
            "eval",
            input.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--backend",
            "auto",
        ],
        &[],
    );
    common::assert_success(&o, "--backend auto");
    let lines = common::stderr_lines(&o);
    let summary = lines.last().expect("a summary line");
    match hardware {
        Some(a) => assert!(
            summary.contains(&a.name),
            "auto skipped {}: {lines:?}",
            a.name
        ),
        None => {
            assert!(
                summary.contains(" on cpu "),
                "auto did not take the CPU: {lines:?}"
            );
            assert!(lines[0].contains("no hardware GPU"), "{lines:?}");
            eprintln!(
                "adapters {:?}: auto took the CPU",
                adapters.iter().map(|a| &a.name).collect::<Vec<_>>()
            );
        }
    }
}

/// Drawing a picture past a 1 ns wait bound is a one-line error, not a hang: every wait of
/// `render`, its picture's readback included, goes through the device's bounded read.
#[test]
fn render_past_its_wait_bound_is_an_error_not_a_hang() {
    let Some(gpu) = common::gpu() else { return };
    let gpu = common::bounded(&gpu, Duration::from_nanos(1));
    let curves = solve(uniform(2, 4_000, 16, 5));
    let (tx, rx) = mpsc::channel();
    let worker = std::thread::spawn(move || {
        let picture = hermite::gpu::render::Picture::DEFAULT;
        let _ = tx.send(hermite::gpu::render::render(&gpu, &curves, &picture).map(|i| i.width));
    });
    let result = rx
        .recv_timeout(Duration::from_secs(120))
        .expect("render with a 1 ns wait bound hung for 2 minutes");
    worker.join().expect("no panic");
    match result {
        Err(e @ Error::Gpu { .. }) => {
            let m = e.to_string();
            assert!(
                m.contains("did not finish within 1ns") || m.contains("never completed"),
                "{m}"
            );
            assert!(!m.contains('\n'), "{m:?}");
        }
        other => panic!("expected Err(Error::Gpu(..)) past a 1 ns bound, got {other:?}"),
    }
}

/// The draw's own readbacks are bounded too: with the samples evaluated under the default
/// bound, each rasteriser's draw and picture readback past a 1 ns bound is a one-line
/// error, not a hang (the tile rasteriser reads its counts back between passes).
#[test]
fn a_draw_past_its_wait_bound_is_an_error_not_a_hang() {
    use hermite::gpu::render::{Canvas, FORMAT, Method, Renderer, RendererOptions, Style, view_of};
    let Some(gpu) = common::gpu() else { return };
    let curves = solve(uniform(2, 4_000, 16, 5));
    let size = [256, 256];
    let view = view_of(&curves, size);
    let resident = gpu
        .evaluate_resident(&curves, &Sampling::PerSegment(16), Derivatives::None)
        .expect("evaluated under the default bound");
    let canvas = Canvas::new(&gpu, &curves, &resident.layout, size).expect("a canvas");
    let gpu = common::bounded(&gpu, Duration::from_nanos(1));
    for method in [Method::Triangles, Method::Tiles] {
        let options = RendererOptions::DEFAULT.with_method(method);
        let renderer = Renderer::new(gpu.device(), FORMAT, &options).expect("a renderer");
        let (tx, rx) = mpsc::channel();
        std::thread::scope(|scope| {
            scope.spawn(|| {
                let r = canvas.draw(&gpu, &renderer, &resident.points, &view, &Style::DEFAULT);
                let _ = tx.send(r.map(|i| i.width));
            });
            let result = rx
                .recv_timeout(Duration::from_secs(120))
                .unwrap_or_else(|_| panic!("{method:?}: a draw past a 1 ns bound hung"));
            match result {
                Err(e @ Error::Gpu { .. }) => {
                    let m = e.to_string();
                    assert!(
                        m.contains("did not finish within 1ns") || m.contains("never completed"),
                        "{method:?}: {m}"
                    );
                    assert!(!m.contains('\n'), "{m:?}");
                }
                other => panic!("{method:?}: expected Err(Error::Gpu(..)), got {other:?}"),
            }
        });
    }
}
