//! `hermite._hermite`: the Rust half of the Python package. The pure-Python layer
//! (`hermite/__init__.py`) checks and shapes the arguments; the functions here read
//! C-contiguous NumPy arrays in place, solve and evaluate with the GIL released, and write
//! into NumPy arrays (large ones in memory reused from freed outputs: `arrays.rs`).

mod arrays;
mod curves;
mod engine;
mod errors;
mod ppoly;
mod report;
mod scipy;

use pyo3::prelude::*;

/// The Rust half of `hermite`.
#[pymodule]
fn _hermite(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<scipy::Spline>()?;
    m.add_class::<curves::Ragged>()?;
    m.add_class::<arrays::Block>()?;
    m.add_function(wrap_pyfunction!(scipy::spline, m)?)?;
    m.add_function(wrap_pyfunction!(curves::curves, m)?)?;
    m.add_function(wrap_pyfunction!(ppoly::ppoly_eval, m)?)?;
    m.add_function(wrap_pyfunction!(ppoly::ppoly_derivative, m)?)?;
    m.add_function(wrap_pyfunction!(ppoly::ppoly_integrate, m)?)?;
    m.add_function(wrap_pyfunction!(ppoly::ppoly_solve, m)?)?;
    m.add_function(wrap_pyfunction!(ppoly::curves_lengths, m)?)?;
    m.add_function(wrap_pyfunction!(ppoly::curves_integrate, m)?)?;
    m.add_function(wrap_pyfunction!(ppoly::curves_roots, m)?)?;
    m.add_function(wrap_pyfunction!(arrays::empty_output, m)?)?;
    m.add_function(wrap_pyfunction!(report::info_json, m)?)?;
    m.add_function(wrap_pyfunction!(report::check_json, m)?)?;
    m.add("F32_TOLERANCE", hermite::check::F32_TOLERANCE)?;
    Ok(())
}
