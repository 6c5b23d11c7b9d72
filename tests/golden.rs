//! `hermite eval` writes byte for byte the CSV, JSON and NPY files that the command wrote
//! before the library/command redesign, for the same inputs and backend: the files in
//! `fixtures/golden/` (see its README). The CPU backend's are exact on every machine; the
//! GPU's are the lavapipe (llvmpipe) lanes kernel's, compared where that is the adapter.

mod common;

use std::path::{Path, PathBuf};

/// (input, output stem, arguments): each written as CSV, JSON and NPY.
const CASES: [(&str, &str, &[&str]); 2] = [
    (
        "mixed.json",
        "mixed.d",
        &["--samples", "5", "--derivatives"],
    ),
    ("three.csv", "three", &["--samples", "3"]),
];

fn golden() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("fixtures/golden")
}

/// Runs every case with `backend` and `envs` into a fresh folder and compares each file
/// (siblings included) with the one in `fixtures/golden/<expected>`.
fn compare(backend: &str, envs: &[(&str, &str)], expected: &str) {
    let dir = common::temp_dir();
    let mut compared = 0;
    for (input, stem, args) in CASES {
        for ext in ["csv", "json", "npy"] {
            let out = dir.path().join(format!("{stem}.{ext}"));
            let input = golden().join(input);
            let mut all = vec![
                "eval",
                input.to_str().unwrap(),
                "-o",
                out.to_str().unwrap(),
                "--backend",
                backend,
            ];
            all.extend_from_slice(args);
            common::assert_success(&common::hermite(&all, envs), &format!("{stem}.{ext}"));
        }
    }
    for entry in std::fs::read_dir(golden().join(expected)).unwrap() {
        let want = entry.unwrap().path();
        let name = want.file_name().unwrap();
        let got = std::fs::read(dir.path().join(name))
            .unwrap_or_else(|e| panic!("{backend}: {} not written: {e}", name.display()));
        if want.extension().is_some_and(|e| e == "json") {
            common::parse_json_output(&dir.path().join(name));
        }
        assert!(
            got == std::fs::read(&want).unwrap(),
            "{backend} {envs:?}: {} differs from fixtures/golden/{expected}",
            name.display()
        );
        compared += 1;
    }
    assert_eq!(compared, 9, "golden files compared");
}

#[test]
fn cpu_output_is_byte_identical_to_the_golden_files() {
    compare("cpu", &[], "cpu");
    // Standard output carries the same bytes as a file.
    let input = golden().join("mixed.json");
    let args = [
        "eval",
        input.to_str().unwrap(),
        "--samples",
        "5",
        "--derivatives",
    ];
    for (format, file) in [("csv", "mixed.d.csv"), ("json", "mixed.d.json")] {
        let mut all = args.to_vec();
        all.extend(["--backend", "cpu", "--format", format]);
        let o = common::hermite(&all, &[]);
        common::assert_success(&o, format);
        assert!(
            o.stdout == std::fs::read(golden().join("cpu").join(file)).unwrap(),
            "{format} on stdout"
        );
    }
}

/// On lavapipe, the lanes kernel's output is the same bytes over both memory paths.
#[test]
fn gpu_output_on_lavapipe_is_byte_identical_to_the_golden_files() {
    let Some(gpu) = common::gpu() else { return };
    if !gpu.info().name.contains("llvmpipe") {
        eprintln!(
            "NOT COMPARED: the GPU golden files are lavapipe's; this adapter is {} (its \
             results are checked against the reference by tests/gpu.rs)",
            gpu.info().name
        );
        return;
    }
    for transfer in ["mapped", "staging"] {
        compare(
            "gpu",
            &[("HERMITE_KERNEL", "lanes"), ("HERMITE_TRANSFER", transfer)],
            "llvmpipe",
        );
    }
}
