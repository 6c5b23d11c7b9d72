//! One `Gpu` shared by many threads, and several `hermite eval --backend gpu` processes at
//! once: every result still matches the f64 reference.

mod common;

use std::process::{Command, Stdio};

use common::random::mixed;
use hermite::check::F32_TOLERANCE;
use hermite::gpu::Gpu;
use hermite::{Derivatives, Sampling, cpu, solve};

use common::{assert_agree, assert_matches_reference};

/// `Gpu` can be shared by reference between threads.
const _: fn() = || {
    fn sync<T: Sync + Send>() {}
    sync::<Gpu>();
};

/// Eight threads, each evaluating several different batches (dimensions, sample counts,
/// derivatives on and off) on the same `Gpu` at once.
fn eight_threads(gpu: &Gpu, rounds: usize, what: &str) {
    std::thread::scope(|scope| {
        for thread in 0..8usize {
            scope.spawn(move || {
                for round in 0..rounds {
                    let dim = 1 + (thread + round) % 4;
                    let per = [1, 2, 7, 64][(thread + 3 * round) % 4];
                    let derivatives = (thread + round) % 2 == 0;
                    let seed = 1000 * thread as u64 + round as u64;
                    let curves = solve(mixed(dim, 12 + 5 * thread + round, seed));
                    let what = format!(
                        "{what}: thread {thread}, round {round}, dim {dim}, S = {per}, \
                         derivatives {derivatives}"
                    );
                    let samples = gpu
                        .evaluate(
                            &curves,
                            &Sampling::PerSegment(per),
                            Derivatives::from_flag(derivatives),
                        )
                        .unwrap_or_else(|e| panic!("{what}: {e}"));
                    assert_matches_reference(&curves, &samples, &what);
                    let fast = cpu::evaluate(
                        &curves,
                        &Sampling::PerSegment(per),
                        Derivatives::from_flag(derivatives),
                    )
                    .unwrap();
                    assert_agree(&curves, &samples, &fast, F32_TOLERANCE, &what);
                }
            });
        }
    });
}

#[test]
fn eight_threads_share_one_gpu() {
    let Some(gpu) = common::gpu() else { return };
    eight_threads(&gpu, 4, "whole batches");
}

/// The same with a small chunk limit, so that every call keeps two chunks in flight many
/// times over while the other threads submit, poll and map theirs (more rounds: a
/// race between one thread's wait and another's map callbacks shows here).
#[test]
fn eight_threads_share_one_gpu_with_many_chunks_each() {
    let Some(gpu) = common::gpu() else { return };
    let gpu = common::capped(&gpu, Some(3001));
    eight_threads(&gpu, 24, "3 KB chunks");
}

/// Four `hermite eval --backend gpu` processes started at once on different inputs; each
/// output matches the reference and the `--backend cpu` output of the same input.
#[test]
fn four_gpu_processes_at_once() {
    let Some(_gpu) = common::gpu() else { return };
    let dir = common::temp_dir();
    let per = 16;
    let inputs: Vec<_> = (0..4)
        .map(|i| {
            let dim = 1 + i;
            let path = dir.path().join(format!("input{i}.json"));
            let curves = common::write_input(
                &path,
                &mixed(dim, 60 + 10 * i, 700 + i as u64),
                common::mixed_knots,
            );
            (dim, path, curves)
        })
        .collect();
    let eval = |input: &std::path::Path, out: &std::path::Path, backend: &str| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_hermite"));
        c.args(["eval", input.to_str().unwrap(), "-o", out.to_str().unwrap()])
            .args(["--samples", "16", "--derivatives", "--backend", backend])
            .stdout(Stdio::null())
            .stderr(Stdio::piped());
        c
    };
    let children: Vec<_> = inputs
        .iter()
        .enumerate()
        .map(|(i, (_, input, _))| {
            let out = dir.path().join(format!("gpu{i}.csv"));
            (
                eval(input, &out, "gpu").spawn().expect("spawn hermite"),
                out,
            )
        })
        .collect();
    let outputs: Vec<_> = children
        .into_iter()
        .map(|(child, out)| (child.wait_with_output().expect("wait for hermite"), out))
        .collect();
    for (i, ((output, out), (dim, input, curves))) in outputs.iter().zip(&inputs).enumerate() {
        common::assert_success(output, &format!("process {i}"));
        let log = String::from_utf8_lossy(&output.stderr);
        assert!(
            !log.contains(" on cpu "),
            "process {i} ran on the CPU: {log}"
        );
        let (rows, gpu) = common::read_csv(out, *dim, per);
        assert_matches_reference(curves, &gpu, &format!("process {i}"));
        let cpu_out = dir.path().join(format!("cpu{i}.csv"));
        let o = eval(input, &cpu_out, "cpu").output().unwrap();
        common::assert_success(&o, &format!("cpu run {i}"));
        let (cpu_rows, cpu) = common::read_csv(&cpu_out, *dim, per);
        assert_eq!(
            rows, cpu_rows,
            "process {i}: spline, segment and t columns differ"
        );
        assert_agree(
            curves,
            &gpu,
            &cpu,
            F32_TOLERANCE,
            &format!("process {i} vs cpu"),
        );
    }
}
