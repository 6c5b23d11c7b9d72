//! The reports a CI job reads: `info --json`, `check --json` (one object per adapter, every
//! end condition × knot spacing × dim), and `bench --compare`. Each field is checked for
//! its type and its sense against what the library itself sees, not only for presence.

mod common;

use std::path::Path;

use serde_json::Value;

use common::{assert_success, hermite, stderr_lines};
use hermite::gpu::GpuOptions;

fn lines(out: &std::process::Output) -> Vec<Value> {
    String::from_utf8(out.stdout.clone())
        .expect("UTF-8")
        .lines()
        .map(|l| serde_json::from_str(l).unwrap_or_else(|e| panic!("{e}: {l}")))
        .collect()
}

fn text(v: &Value, key: &str) -> String {
    v[key]
        .as_str()
        .unwrap_or_else(|| panic!("{key} missing or not a string in {v}"))
        .to_string()
}

fn count(v: &Value, key: &str) -> u64 {
    v[key]
        .as_u64()
        .unwrap_or_else(|| panic!("{key} missing or not a count in {v}"))
}

fn number(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} missing or not a number in {v}"))
}

/// The adapters the library finds under this environment, best first.
fn adapters() -> Vec<wgpu::AdapterInfo> {
    GpuOptions::from_env().unwrap().adapter().list().0
}

fn assert_host(h: &Value) {
    assert!(!text(h, "cpu").is_empty(), "{h}");
    assert!(count(h, "cores") >= 1, "{h}");
    assert_eq!(text(h, "os"), std::env::consts::OS);
    assert_eq!(text(h, "arch"), std::env::consts::ARCH);
    if cfg!(target_arch = "x86_64") && cfg!(target_os = "linux") {
        assert!(h["cpu_family"].is_u64() && h["cpu_model"].is_u64(), "{h}");
    }
}

fn assert_adapter(a: &Value, info: &wgpu::AdapterInfo) {
    assert_eq!(text(a, "name"), info.name);
    assert_eq!(count(a, "vendor"), u64::from(info.vendor));
    assert_eq!(count(a, "device"), u64::from(info.device));
    assert_eq!(text(a, "driver"), info.driver);
    assert_eq!(text(a, "driver_info"), info.driver_info);
    assert_eq!(text(a, "backend"), info.backend.to_str());
    let kinds = [
        "discrete_gpu",
        "integrated_gpu",
        "virtual_gpu",
        "cpu",
        "other",
    ];
    assert!(kinds.contains(&text(a, "device_type").as_str()), "{a}");
    assert_eq!(
        text(a, "device_type") == "cpu",
        info.device_type == wgpu::DeviceType::Cpu
    );
}

#[test]
fn info_json_lists_every_adapter_with_what_it_offers() {
    let out = hermite(&["info", "--json"], &[]);
    assert_success(&out, "info --json");
    let all = lines(&out);
    assert_eq!(all.len(), 1, "one object");
    let info = &all[0];
    assert_eq!(text(info, "hermite_version"), env!("CARGO_PKG_VERSION"));
    assert_host(&info["host"]);
    let found = adapters();
    let listed = info["adapters"].as_array().expect("adapters");
    assert_eq!(listed.len(), found.len(), "{info}");
    if common::gpu().is_some() {
        assert!(!listed.is_empty());
    }
    for (i, (a, f)) in listed.iter().zip(&found).enumerate() {
        assert_eq!(count(a, "index"), i as u64);
        assert_adapter(a, f);
        let features = a["features"].as_array().expect("features");
        for name in features {
            let name = name.as_str().expect("a feature name");
            assert!(
                wgpu::Features::from_name(name).is_some(),
                "{name} is not a wgpu feature"
            );
        }
        let timestamps = a["timestamps"].as_bool().expect("timestamps");
        assert_eq!(timestamps, features.iter().any(|f| f == "TIMESTAMP_QUERY"));
        let limits = &a["limits"];
        assert!(number(limits, "maxStorageBufferBindingSize") >= f64::from(1 << 20));
        assert!(number(limits, "maxComputeWorkgroupsPerDimension") >= 1.0);
        assert!(!text(a, "why").is_empty());
    }
    // Exactly the adapter the library opens is chosen; auto takes hardware only.
    let chosen: Vec<&Value> = listed.iter().filter(|a| a["chosen"] == true).collect();
    match common::gpu() {
        Some(gpu) => {
            assert_eq!(chosen.len(), 1, "{info}");
            assert_eq!(text(chosen[0], "name"), gpu.info().name);
            assert_eq!(info["chosen"], chosen[0]["index"]);
        }
        None => assert!(chosen.is_empty() && info["chosen"].is_null()),
    }
    match info["auto"].as_u64() {
        Some(i) => {
            let a = &listed[i as usize];
            assert!(
                a["auto"] == true && text(a, "device_type").ends_with("_gpu"),
                "{a}"
            );
        }
        None => {
            for a in listed {
                let software = matches!(text(a, "device_type").as_str(), "cpu" | "other");
                let filtered = text(a, "why").contains("WGPU_ADAPTER_NAME");
                assert!(a["auto"] == false && (software || filtered), "{a}");
            }
        }
    }
    assert!(text(info, "why").len() > 10 && text(info, "auto_why").len() > 10);

    // The text says the same, without Rust's Debug output.
    let out = hermite(&["info"], &[]);
    assert_success(&out, "info");
    let prose = String::from_utf8(out.stdout).unwrap();
    for a in &found {
        assert!(prose.contains(&a.name), "{prose}");
    }
    assert!(
        prose.contains("chosen:") && prose.contains("--backend auto:"),
        "{prose}"
    );
    assert!(
        !prose.contains("Features(") && !prose.contains(" { "),
        "{prose}"
    );
}

#[test]
fn info_says_why_nothing_matches_an_adapter_name() {
    let out = hermite(
        &["info", "--json"],
        &[("WGPU_ADAPTER_NAME", "no such adapter")],
    );
    assert_success(&out, "info --json");
    let info = &lines(&out)[0];
    assert!(info["chosen"].is_null(), "{info}");
    assert_eq!(text(info, "adapter_name"), "no such adapter");
    for a in info["adapters"].as_array().unwrap() {
        assert!(
            a["chosen"] == false && text(a, "why").contains("WGPU_ADAPTER_NAME"),
            "{a}"
        );
    }
}

/// Every field of one adapter's check, against the options it ran with.
fn assert_check(r: &Value, splines: u64, tolerance: Option<f64>) {
    assert_eq!(text(r, "hermite_version"), env!("CARGO_PKG_VERSION"));
    assert_host(&r["host"]);
    assert_eq!(count(r, "splines"), splines);
    assert!(r["passed"] == true, "{r}");
    assert!(r.get("error").is_none(), "{r}");
    assert_eq!(count(r, "outside"), 0);
    let limit = number(r, "tolerance");
    assert_eq!(limit, hermite::check::F32_TOLERANCE);
    let rel = number(r, "max_relative_error");
    assert!(rel > 0.0 && rel <= limit, "{r}");
    assert!(number(r, "max_abs_error") >= 0.0);
    assert!(count(r, "worst_spline") < splines);
    assert!(number(r, "seconds") > 0.0);
    // The parts add up to the whole, and the worst part is the whole's worst.
    let total = count(r, "samples");
    let modes = r["sampling"].as_array().expect("sampling");
    let names: Vec<String> = modes.iter().map(|m| text(m, "sampling")).collect();
    let mut want = vec!["per_segment", "at_parameters", "slope_rules"];
    if tolerance.is_some() {
        want.push("tolerance");
    }
    assert_eq!(names, want);
    assert_eq!(
        modes.iter().map(|m| count(m, "samples")).sum::<u64>(),
        total
    );
    let groups = r["breakdown"].as_array().expect("breakdown");
    // Every end condition x knot spacing x dim, and every rule x spacing x dim once each
    // batch has enough splines (flat rule splines take uniform knots for chordal ones).
    if splines >= 200 {
        assert_eq!(
            groups.len(),
            (6 + 4) * 4 * 4,
            "every end or rule x knots x dim"
        );
    } else {
        assert!(groups.len() >= 6 * 4 * 4, "{} groups", groups.len());
    }
    // Each spline counted once in the mixed batch and once in the rules batch.
    assert_eq!(
        groups.iter().map(|g| count(g, "splines")).sum::<u64>(),
        2 * splines
    );
    assert_eq!(
        groups.iter().map(|g| count(g, "samples")).sum::<u64>(),
        total
    );
    let worst = groups
        .iter()
        .map(|g| number(g, "max_relative_error"))
        .fold(0.0, f64::max);
    assert_eq!(worst, rel);
    let ends: Vec<&str> = common::random::ENDS
        .iter()
        .chain(&common::random::RULES)
        .copied()
        .collect();
    let spacings = common::random::KNOTS;
    for g in groups {
        assert!(ends.contains(&text(g, "end").as_str()), "{g}");
        assert!(spacings.contains(&text(g, "knots").as_str()), "{g}");
        assert!((1..=4).contains(&count(g, "dim")), "{g}");
        assert!(count(g, "splines") >= 1 && count(g, "outside") == 0, "{g}");
    }
    match tolerance {
        Some(t) => {
            let p = &r["polyline"];
            assert_eq!(number(p, "tolerance"), t);
            let far = number(p, "largest_distance");
            assert!(far > 0.0 && far <= t, "{p}");
            assert!(
                p["within"] == true && number(p, "points_per_segment") >= 1.0,
                "{p}"
            );
            assert!(count(p, "samples") > 0 && count(p, "worst_spline") < splines);
        }
        None => assert!(r["polyline"].is_null()),
    }
}

#[test]
fn check_json_covers_every_end_knots_and_dim() {
    let Some(gpu) = common::gpu() else { return };
    let out = hermite(
        &["check", "--json", "--splines", "200", "--tolerance", "0.01"],
        &[],
    );
    assert_success(&out, "check --json");
    let reports = lines(&out);
    assert_eq!(reports.len(), 1);
    assert_check(&reports[0], 200, Some(0.01));
    assert_adapter(&reports[0]["adapter"], gpu.info());
    assert!(text(&reports[0], "device").starts_with(&gpu.info().name));
}

#[test]
fn check_all_adapters_gives_one_object_each_and_honours_the_name() {
    if common::gpu().is_none() {
        return;
    }
    let found = adapters();
    let args = ["check", "--json", "--all-adapters", "--splines", "96"];
    let out = hermite(&args, &[]);
    assert_success(&out, "check --all-adapters");
    let reports = lines(&out);
    assert_eq!(reports.len(), found.len(), "one object per adapter");
    for (r, a) in reports.iter().zip(&found) {
        assert_check(r, 96, None);
        assert_adapter(&r["adapter"], a);
    }
    // WGPU_ADAPTER_NAME still selects: one adapter by its name, none by another.
    let name = found[0].name.as_str();
    let out = hermite(&args, &[("WGPU_ADAPTER_NAME", name)]);
    assert_success(&out, "check --all-adapters, one named");
    let one = lines(&out);
    assert_eq!(
        one.len(),
        found
            .iter()
            .filter(|a| a.name.to_lowercase().contains(&name.to_lowercase()))
            .count()
    );
    assert_eq!(text(&one[0]["adapter"], "name"), name);
    let out = hermite(&args, &[("WGPU_ADAPTER_NAME", "no such adapter")]);
    assert_eq!(out.status.code(), Some(2));
    let lines = stderr_lines(&out);
    assert_eq!(lines.len(), 1, "{lines:?}");
    assert!(lines[0].contains("no such adapter"), "{lines:?}");
}

/// `hermite bench --json` on a small batch, into `path`.
fn baseline(path: &Path) -> Vec<Value> {
    let mut args = vec!["bench", "--json", "--splines", "1000", "--runs", "5"];
    if common::gpu().is_none() {
        args.extend(["--backend", "cpu"]);
    }
    let out = hermite(&args, &[]);
    assert_success(&out, "bench --json");
    std::fs::write(path, &out.stdout).unwrap();
    lines(&out)
}

/// Through the binary: the baseline's configuration is run again and every ratio compared.
/// Whether a ratio holds within 35 % from one invocation to the next depends on the load of
/// the machine running the tests, so the verdicts on a baseline twice as fast, and on
/// itself, are tested on fixed figures in `src/cli/bench/compare.rs`; here a margin of 99 % must
/// pass and a baseline a hundred times as fast must fail.
#[test]
fn compare_runs_the_baselines_configuration_and_judges_each_ratio() {
    let dir = common::temp_dir();
    let path = dir.path().join("baseline.json");
    let figures = baseline(&path);
    let base = path.to_str().unwrap();

    let out = hermite(
        &["bench", "--compare", base, "--margin", "0.99", "--json"],
        &[],
    );
    assert_success(&out, "bench --compare itself");
    let all = lines(&out);
    let (rows, again): (Vec<&Value>, Vec<&Value>) =
        all.iter().partition(|v| v.get("compare").is_some());
    assert_eq!(
        again.len(),
        figures.len(),
        "the same backends measured again"
    );
    for (a, b) in again.iter().zip(&figures) {
        for key in [
            "backend",
            "splines",
            "points",
            "samples_per_segment",
            "dim",
            "runs",
        ] {
            assert_eq!(a[key], b[key], "{key}: the baseline's configuration");
        }
    }
    let timed = figures
        .iter()
        .any(|f| f["device_kernel_fraction_of_ceiling"].is_number());
    assert_eq!(
        rows.len(),
        2 * figures.len() + usize::from(timed),
        "{rows:?}"
    );
    for r in &rows {
        assert_eq!(text(r, "compare"), base);
        assert!(r["regressed"] == false, "{r}");
        assert_eq!(number(r, "margin"), 0.99);
        let change = number(r, "now") / number(r, "baseline") - 1.0;
        assert!((change - number(r, "change")).abs() < 1e-9, "{r}");
    }

    let doctored: Vec<String> = figures
        .iter()
        .map(|f| {
            let mut f = f.clone();
            for key in [
                "kernel_fraction_of_ceiling",
                "end_to_end_fraction_of_ceiling",
                "device_kernel_fraction_of_ceiling",
            ] {
                if let Some(v) = f[key].as_f64() {
                    f[key] = Value::from(100.0 * v);
                }
            }
            f.to_string()
        })
        .collect();
    let fast = dir.path().join("fast.json");
    std::fs::write(&fast, doctored.join("\n")).unwrap();
    let out = hermite(&["bench", "--compare", fast.to_str().unwrap()], &[]);
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let prose = String::from_utf8(out.stdout).unwrap();
    assert!(
        prose.contains("REGRESSED") && prose.contains("compare FAILED"),
        "{prose}"
    );

    // A baseline that is not one: one line, exit 2.
    let bad = dir.path().join("bad.json");
    std::fs::write(&bad, "{\"backend\": \"gpu\"}\n").unwrap();
    for (file, want) in [
        (&bad, "not a figure"),
        (&dir.path().join("missing.json"), "missing.json"),
    ] {
        let out = hermite(&["bench", "--compare", file.to_str().unwrap()], &[]);
        assert_eq!(out.status.code(), Some(2));
        let lines = stderr_lines(&out);
        assert_eq!(lines.len(), 1, "{lines:?}");
        assert!(lines[0].contains(want), "{lines:?}");
    }
    let out = hermite(&["bench", "--compare", base, "--splines", "5"], &[]);
    assert_eq!(
        out.status.code(),
        Some(2),
        "--compare takes the baseline's configuration"
    );
}
