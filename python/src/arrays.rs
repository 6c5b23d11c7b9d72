//! The element types the evaluators write, and NumPy arrays made and filled once: large
//! ones in memory that is taken back when NumPy frees them (see [`empty`]).

use std::sync::Mutex;

use numpy::ndarray::{ArrayViewD, IxDyn};
use numpy::{PyArrayDyn, PyArrayMethods};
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

/// An output array from this size on is a [`Block`]'s.
const POOLED_BYTES: usize = 8 << 20;
/// How many freed blocks are kept, and their largest total.
const KEPT: usize = 2;
const KEPT_BYTES: usize = 2 << 30;

/// Blocks freed by NumPy, newest last, for the next large output.
static FREED: Mutex<Vec<Vec<u64>>> = Mutex::new(Vec::new());

/// The memory of a large output array, its base object: when NumPy frees the array, the
/// memory goes back to [`FREED`] instead of to the system, so that the next output of
/// about its size is written into pages already faulted in, as the library's callers
/// write into a buffer they reuse, rather than into fresh ones (a page fault and the
/// kernel's zeroing per page: 385 MB of results cost more to fault in than to compute).
#[pyclass(frozen, module = "hermite._hermite")]
pub struct Block(Mutex<Vec<u64>>);

impl Drop for Block {
    fn drop(&mut self) {
        let block = std::mem::take(self.0.get_mut().unwrap_or_else(|e| e.into_inner()));
        let mut freed = FREED.lock().unwrap_or_else(|e| e.into_inner());
        freed.push(block);
        while freed.len() > KEPT || freed.iter().map(|b| b.len() * 8).sum::<usize>() > KEPT_BYTES {
            freed.remove(0); // the oldest goes back to the system
        }
    }
}

/// `words` u64 of memory: the smallest freed block holding them and at most twice as
/// large, else fresh zeroed memory (advised as huge pages before it is touched).
fn take(words: usize) -> Vec<u64> {
    let mut freed = FREED.lock().unwrap_or_else(|e| e.into_inner());
    let fits = (0..freed.len())
        .filter(|&i| (words..=2 * words).contains(&freed[i].len()))
        .min_by_key(|&i| freed[i].len());
    match fits {
        Some(i) => freed.swap_remove(i),
        None => {
            drop(freed);
            hermite::testing::zeroed_vec(words)
        }
    }
}

/// A C-contiguous array of `shape`, its contents unspecified (as `numpy.empty`'s): NumPy's
/// own below [`POOLED_BYTES`], else a [`Block`]'s.
pub fn empty<'py, T: Float + numpy::Element>(
    py: Python<'py>,
    shape: &[usize],
) -> PyResult<Bound<'py, PyArrayDyn<T>>> {
    const { assert!(8 % size_of::<T>() == 0 && align_of::<T>() <= 8) };
    let bytes = shape.iter().product::<usize>() * size_of::<T>();
    if bytes < POOLED_BYTES {
        // SAFETY: every element is plain data; the callers write each before it is read,
        // as after numpy.empty.
        return Ok(unsafe { PyArrayDyn::<T>::new(py, shape, false) });
    }
    let block = Bound::new(py, Block(Mutex::new(take(bytes.div_ceil(8)))))?;
    let data = block
        .get()
        .0
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .as_mut_ptr()
        .cast::<T>();
    // SAFETY: the block holds at least `bytes`, aligned for T, and is the array's base
    // object, so it outlives the array; its Vec is never resized while it is a base.
    unsafe {
        let view = ArrayViewD::from_shape_ptr(IxDyn(shape), data);
        Ok(PyArrayDyn::borrow_from_array(&view, block.into_any()))
    }
}

/// `numpy.empty(shape, dtype)` for outputs (`dtype` `'f'` float32 or `'d'` float64), large
/// ones in memory reused from freed outputs (see [`Block`]).
#[pyfunction]
pub fn empty_output<'py>(
    py: Python<'py>,
    shape: Vec<usize>,
    dtype: &str,
) -> PyResult<Bound<'py, PyAny>> {
    match dtype {
        "d" => Ok(empty::<f64>(py, &shape)?.into_any()),
        "f" => Ok(empty::<f32>(py, &shape)?.into_any()),
        other => Err(invalid(format!("dtype {other:?}: expected 'f' or 'd'"))),
    }
}

/// Makes `arrays` fresh `(len, dim)` NumPy arrays of `T` (points, then the derivatives),
/// lets `fill` write them once with the GIL released, and sets each in `dict` under its name.
pub fn fill_arrays<T: Float + numpy::Element>(
    py: Python<'_>,
    dict: &Bound<'_, PyDict>,
    arrays: usize,
    [len, dim]: [usize; 2],
    fill: impl Send + FnOnce(&mut [T], Option<&mut [T]>, Option<&mut [T]>) -> hermite::Result<()>,
) -> PyResult<()> {
    let outs = (0..arrays)
        .map(|_| empty::<T>(py, &[len, dim]))
        .collect::<PyResult<Vec<_>>>()?;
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
