//! The command's `info --json` and `check --json` objects, as JSON text the Python layer
//! loads: the library's (`hermite::testing::report` and `hermite::testing::check`, which
//! the command prints), so the same keys and, for the same options on the same adapter,
//! the same values (but the time a check took). A test compares them with the command's.

use std::time::Instant;

use pyo3::prelude::*;

use hermite::gpu::{Gpu, GpuOptions};
use hermite::testing::check::{Plan, Report, run_on};
use hermite::testing::report::survey;

use crate::errors::py_err;

/// `hermite info --json`: every adapter, what it offers, and which one is chosen and why.
#[pyfunction]
pub fn info_json(py: Python<'_>) -> PyResult<String> {
    let options = GpuOptions::from_env().map_err(py_err)?;
    let info = py.detach(|| survey(&options));
    Ok(serde_json::to_string(&info).expect("info serialises"))
}

/// `hermite check --json` on the chosen adapter: the same random batches (from `seed`),
/// passes and figures as the command's.
#[pyfunction]
#[pyo3(signature = (splines, seed, samples, tolerance=None))]
pub fn check_json(
    py: Python<'_>,
    splines: usize,
    seed: u64,
    samples: u32,
    tolerance: Option<f64>,
) -> PyResult<String> {
    let plan = Plan {
        splines,
        seed,
        samples,
        tolerance,
        spacing: None,
    };
    plan.validate().map_err(py_err)?;
    let options = GpuOptions::from_env().map_err(py_err)?;
    let started = Instant::now();
    let mut report = py
        .detach(|| {
            let gpu = Gpu::with_options(&options)?;
            let mut report = Report::new(gpu.info(), &plan);
            run_on(&gpu, &plan, &mut report, &mut ())?;
            Ok::<_, hermite::Error>(report)
        })
        .map_err(py_err)?;
    report.seconds = started.elapsed().as_secs_f64();
    Ok(serde_json::to_string(&report).expect("report serialises"))
}
