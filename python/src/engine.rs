//! Where an evaluation runs: the CPU, or a GPU opened once per process.

use std::sync::OnceLock;

use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;

use hermite::gpu::{Gpu, GpuOptions};

use crate::errors::invalid;

/// Where an evaluation runs.
#[derive(Clone, Copy)]
pub enum Engine {
    Cpu,
    Gpu(&'static Gpu),
}

/// The GPU any adapter gives (`backend='gpu'`), opened once per process.
static ANY_GPU: OnceLock<Result<Gpu, String>> = OnceLock::new();
/// A hardware GPU (`backend='auto'`), opened once per process.
static HARDWARE_GPU: OnceLock<Result<Gpu, String>> = OnceLock::new();

fn open_gpu(hardware_only: bool) -> Result<Gpu, String> {
    let options = GpuOptions::from_env().map_err(|e| e.to_string())?;
    let adapter = options.adapter().clone().with_hardware_only(hardware_only);
    let options = options.with_adapter(adapter);
    Gpu::with_options(&options).map_err(|e| e.to_string())
}

/// `'cpu'`, `'gpu'` (any adapter, software included; an error when there is none) or
/// `'auto'` (a hardware GPU, else the CPU), as the command's `--backend`.
pub fn engine(py: Python<'_>, backend: &str) -> PyResult<Engine> {
    match backend {
        "cpu" => Ok(Engine::Cpu),
        "gpu" => match py.detach(|| ANY_GPU.get_or_init(|| open_gpu(false))) {
            Ok(gpu) => Ok(Engine::Gpu(gpu)),
            Err(e) => Err(PyRuntimeError::new_err(e.clone())),
        },
        "auto" => match py.detach(|| HARDWARE_GPU.get_or_init(|| open_gpu(true))) {
            Ok(gpu) => Ok(Engine::Gpu(gpu)),
            Err(_) => Ok(Engine::Cpu),
        },
        other => Err(invalid(format!(
            "backend {other:?}: expected 'cpu', 'gpu' or 'auto'"
        ))),
    }
}
