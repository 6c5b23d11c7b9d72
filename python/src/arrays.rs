//! The element types the evaluators write, and NumPy arrays made and filled once.

use numpy::{PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use hermite::{Curves, Layout, Samples, cpu};

use crate::engine::Engine;
use crate::errors::{invalid, py_err};

pub fn check_out(found: &[usize], expected: &[usize]) -> PyResult<()> {
    if found != expected {
        return Err(invalid(format!(
            "out has shape {found:?}, expected {expected:?}"
        )));
    }
    Ok(())
}

/// A number the evaluators write: f64 (the reference) or f32 (the fast path or the GPU).
pub trait Float: Copy + Default + Send + Sync + 'static {
    /// `v` rounded to this type.
    fn from_f64(v: f64) -> Self;

    /// Evaluates `curves` laid out by `layout` into the three arrays.
    fn evaluate(
        curves: &Curves,
        layout: &Layout,
        engine: Engine,
        points: &mut [Self],
        d1: Option<&mut [Self]>,
        d2: Option<&mut [Self]>,
    ) -> hermite::Result<()>;
}

impl Float for f64 {
    fn from_f64(v: f64) -> Self {
        v
    }
    fn evaluate(
        curves: &Curves,
        layout: &Layout,
        _engine: Engine,
        points: &mut [f64],
        d1: Option<&mut [f64]>,
        d2: Option<&mut [f64]>,
    ) -> hermite::Result<()> {
        cpu::reference_into(curves, layout, points, d1, d2)
    }
}

impl Float for f32 {
    fn from_f64(v: f64) -> Self {
        v as f32
    }
    fn evaluate(
        curves: &Curves,
        layout: &Layout,
        engine: Engine,
        points: &mut [f32],
        d1: Option<&mut [f32]>,
        d2: Option<&mut [f32]>,
    ) -> hermite::Result<()> {
        match engine {
            Engine::Cpu => cpu::evaluate_into(curves, layout, points, d1, d2),
            Engine::Gpu(gpu) => {
                // The device's results come back in the library's own memory: one copy.
                let s: Samples = gpu.evaluate(curves, &layout.sampling, layout.derivatives)?;
                points.copy_from_slice(&s.points);
                if let (Some(o), Some(s)) = (d1, &s.derivatives) {
                    o.copy_from_slice(s);
                }
                if let (Some(o), Some(s)) = (d2, &s.second_derivatives) {
                    o.copy_from_slice(s);
                }
                Ok(())
            }
        }
    }
}

/// Makes `arrays` fresh `(len, dim)` NumPy arrays of `T` (points, then the derivatives),
/// lets `fill` write them once with the GIL released, and sets each in `dict` under its name.
pub fn fill_arrays<T: numpy::Element + Send>(
    py: Python<'_>,
    dict: &Bound<'_, PyDict>,
    arrays: usize,
    [len, dim]: [usize; 2],
    fill: impl Send + FnOnce(&mut [T], Option<&mut [T]>, Option<&mut [T]>) -> hermite::Result<()>,
) -> PyResult<()> {
    let outs: Vec<_> = (0..arrays)
        .map(|_| PyArray2::<T>::zeros(py, [len, dim], false))
        .collect();
    {
        let mut rws: Vec<_> = outs.iter().map(|a| a.readwrite()).collect();
        let mut slices = rws
            .iter_mut()
            .map(|r| r.as_slice_mut())
            .collect::<Result<Vec<_>, _>>()?
            .into_iter();
        let p = slices.next().expect("points");
        let (d1, d2) = (slices.next(), slices.next());
        py.detach(|| fill(p, d1, d2)).map_err(py_err)?;
    }
    for (name, a) in ["points", "derivatives", "second_derivatives"]
        .iter()
        .zip(&outs)
    {
        dict.set_item(*name, a)?;
    }
    Ok(())
}
