//! `hermite bench --compare BASELINE`: the baseline's configuration measured again, and
//! each ratio to its ceiling set against the baseline's. Ratios, not times: a ceiling
//! measured in the same runs cancels most of what a shared machine's load does to both.

use std::path::Path;
use std::process::ExitCode;

use serde::Serialize;
use serde_json::Value;

use hermite::gpu::{Shape, Transfer};
use hermite::{Error, Result};

use super::figures::{measure, print};
use super::options::{Backends, Options, validate};

/// The ratios compared, each with its spread beside it (`NAME_spread`).
const RATIOS: [&str; 3] = [
    "kernel_fraction_of_ceiling",
    "end_to_end_fraction_of_ceiling",
    "device_kernel_fraction_of_ceiling",
];

/// The widest a margin grows with noise: a ratio that halves always fails.
const MAX_MARGIN: f64 = 0.35;

/// One ratio of one backend, then and now.
#[derive(Debug, Serialize)]
struct Row {
    compare: String,
    backend: String,
    ratio: &'static str,
    baseline: f64,
    now: f64,
    /// now / baseline - 1.
    change: f64,
    /// The fall allowed: `--margin`, or three times both runs' spreads (at most 35 %) if larger.
    margin: f64,
    regressed: bool,
}

/// Runs the comparison; exit 1 when a ratio regressed.
pub(super) fn compare(path: &Path, o: &Options) -> Result<ExitCode> {
    validate(o)?;
    if !(0.0..1.0).contains(&o.margin) {
        return Err(Error::Invalid(format!(
            "--margin {}: expected a fraction in [0, 1)",
            o.margin
        )));
    }
    let name = path.display().to_string();
    let baseline = read(path)?;
    let options =
        configuration(&baseline, o).map_err(|e| Error::Invalid(format!("{name}: {e}")))?;
    let figures = measure(&options)?;
    print(o.json, &figures);
    let now: Vec<Value> = figures
        .iter()
        .map(|f| serde_json::to_value(f).expect("figures serialise"))
        .collect();
    for (b, n) in baseline.iter().zip(&now) {
        for key in ["host", "device"] {
            if b[key] != n[key] {
                eprintln!(
                    "hermite: the baseline's {key} was {}, this run's is {}: its ratios may not carry over",
                    b[key], n[key]
                );
            }
        }
    }
    let rows = rows(&name, &baseline, &now, o.margin);
    let mut regressed = false;
    if !o.json {
        println!("ratio to ceiling against {name}:");
    }
    for r in &rows {
        regressed |= r.regressed;
        if o.json {
            println!("{}", serde_json::to_string(r).expect("rows serialise"));
        } else {
            println!(
                "  {:>3} {:<36} {:6.1}% -> {:6.1}%  {:+6.1}%  (margin {:4.1}%)  {}",
                r.backend,
                r.ratio,
                100.0 * r.baseline,
                100.0 * r.now,
                100.0 * r.change,
                100.0 * r.margin,
                if r.regressed { "REGRESSED" } else { "ok" }
            );
        }
    }
    if !o.json {
        println!(
            "{}",
            if regressed {
                "compare FAILED: a ratio fell by more than its margin"
            } else {
                "compare passed"
            }
        );
    }
    Ok(if regressed {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

/// The baseline's figures: one JSON object per line, as `hermite bench --json` prints.
fn read(path: &Path) -> Result<Vec<Value>> {
    let name = path.display();
    let text = std::fs::read_to_string(path)
        .map_err(|e| Error::Invalid(format!("--compare {name}: {e}")))?;
    let mut figures = Vec::new();
    for (i, line) in text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
    {
        let v: Value = serde_json::from_str(line)
            .map_err(|e| Error::Invalid(format!("{name}: line {}: {e}", i + 1)))?;
        if v.get("tolerance").is_some() || v.get("sweep").is_some() {
            return Err(Error::Invalid(format!(
                "{name}: line {}: --compare takes the figures of `hermite bench --json` with \
                 --samples, not --tolerance or --sweep",
                i + 1
            )));
        }
        if !matches!(v["backend"].as_str(), Some("cpu" | "gpu"))
            || !v["kernel_fraction_of_ceiling"].is_number()
        {
            return Err(Error::Invalid(format!(
                "{name}: line {}: not a figure of `hermite bench --json`",
                i + 1
            )));
        }
        figures.push(v);
    }
    if figures.is_empty() {
        return Err(Error::Invalid(format!(
            "{name}: no figures (expected the output of `hermite bench --json`)"
        )));
    }
    Ok(figures)
}

/// The options the baseline ran with.
fn configuration(baseline: &[Value], o: &Options) -> std::result::Result<Options, String> {
    let first = &baseline[0];
    let count = |key: &str| -> std::result::Result<u64, String> {
        first[key]
            .as_u64()
            .ok_or_else(|| format!("{key} missing or not a count"))
    };
    let has = |b: &str| baseline.iter().any(|v| v["backend"] == b);
    let gpu = baseline.iter().find(|v| v["backend"] == "gpu");
    let shape = gpu
        .and_then(|g| g["kernel_shape"].as_str())
        .map(|s| Shape::from_name(s).ok_or_else(|| format!("kernel_shape {s:?}")))
        .transpose()?;
    let transfer = gpu
        .and_then(|g| g["transfer"].as_str())
        .map(|t| Transfer::from_name(t).ok_or_else(|| format!("transfer {t:?}")))
        .transpose()?;
    Ok(Options {
        splines: count("splines")? as usize,
        points: count("points")? as usize,
        samples: u32::try_from(count("samples_per_segment")?).map_err(|e| e.to_string())?,
        dim: count("dim")? as usize,
        backend: match (has("cpu"), has("gpu")) {
            (true, true) => Backends::Both,
            (false, true) => Backends::Gpu,
            _ => Backends::Cpu,
        },
        runs: first["runs"].as_u64().unwrap_or(5) as usize,
        chunk_mib: first["chunk_mib"].as_u64(),
        compare: None,
        shape,
        transfer,
        ..o.clone()
    })
}

/// Each ratio both runs have, per backend, with its verdict.
fn rows(name: &str, baseline: &[Value], now: &[Value], margin: f64) -> Vec<Row> {
    let mut rows = Vec::new();
    for b in baseline {
        let Some(n) = now.iter().find(|n| n["backend"] == b["backend"]) else {
            continue;
        };
        for ratio in RATIOS {
            let (Some(was), Some(is)) = (b[ratio].as_f64(), n[ratio].as_f64()) else {
                continue;
            };
            let spread = |v: &Value| v[format!("{ratio}_spread")].as_f64().unwrap_or(0.0);
            let allowed = (3.0 * (spread(b) + spread(n))).min(MAX_MARGIN).max(margin);
            let change = is / was - 1.0;
            rows.push(Row {
                compare: name.to_string(),
                backend: b["backend"].as_str().unwrap_or_default().to_string(),
                ratio,
                baseline: was,
                now: is,
                change,
                margin: allowed,
                regressed: change < -allowed,
            });
        }
    }
    rows
}

#[cfg(test)]
mod tests {
    use super::*;

    fn figure(backend: &str, kernel: f64, e2e: f64, spread: f64) -> Value {
        serde_json::json!({
            "backend": backend,
            "kernel_fraction_of_ceiling": kernel,
            "kernel_fraction_of_ceiling_spread": spread,
            "end_to_end_fraction_of_ceiling": e2e,
            "end_to_end_fraction_of_ceiling_spread": spread,
            "device_kernel_fraction_of_ceiling": null,
        })
    }

    /// Against itself every ratio is unchanged and passes; against a baseline twice as fast
    /// every ratio has halved and fails, whatever the noise (the margin stops at 35 %).
    #[test]
    fn itself_passes_and_twice_as_fast_fails() {
        for spread in [0.0, 0.02, 0.5] {
            let now = [
                figure("cpu", 0.8, 0.7, spread),
                figure("gpu", 0.44, 0.35, spread),
            ];
            let same = rows("b", &now, &now, 0.1);
            assert_eq!(
                same.len(),
                4,
                "two ratios each; the null device ratio is skipped"
            );
            assert!(same.iter().all(|r| r.change == 0.0 && !r.regressed));
            let fast = [
                figure("cpu", 1.6, 1.4, spread),
                figure("gpu", 0.88, 0.7, spread),
            ];
            let halved = rows("b", &fast, &now, 0.1);
            assert!(
                halved
                    .iter()
                    .all(|r| (r.change + 0.5).abs() < 1e-12 && r.regressed)
            );
        }
    }

    /// The margin is `--margin`, or three times the two runs' spreads when larger, capped
    /// at 35 % (a cap that does not lower the caller's own margin).
    #[test]
    fn the_margin_widens_with_noise() {
        let base = [figure("gpu", 0.5, 0.4, 0.05)];
        let now = [figure("gpu", 0.36, 0.4, 0.05)]; // the kernel ratio fell 28 %
        let r = &rows("b", &base, &now, 0.1)[0];
        assert!((r.margin - 0.3).abs() < 1e-12 && !r.regressed, "{r:?}");
        let quiet = [figure("gpu", 0.36, 0.4, 0.0)];
        let r = &rows("b", &[figure("gpu", 0.5, 0.4, 0.0)], &quiet, 0.1)[0];
        assert!((r.margin - 0.1).abs() < 1e-12 && r.regressed, "{r:?}");
        let loud = [figure("gpu", 0.36, 0.4, 1.0)];
        assert!((rows("b", &loud, &loud, 0.1)[0].margin - MAX_MARGIN).abs() < 1e-12);
        assert!((rows("b", &loud, &loud, 0.6)[0].margin - 0.6).abs() < 1e-12);
    }
}
