//! The command's ragged batches: `hermite.Curves`, solved when built, sampled per segment,
//! within a tolerance or at given parameters, and compared with the f64 reference.

use numpy::{PyArray1, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use hermite::{Batch, Curves, Derivatives, End, Error, Extrapolate, Knots, Layout};
use hermite::{Parameters, Sampling, cpu};

use crate::arrays::fill_arrays;
use crate::engine::{Engine, engine};
use crate::errors::{invalid, py_err};

/// What `Ragged.evaluate` is asked, a dict with every key: `how` is `samples` (per
/// segment, `value` of them), `tolerance` (`value` in the points' units) or `at` (`params`
/// with `param_offsets`, the total appended, and `extrapolate`); `derivatives` 0, 1 or 2;
/// `backend` as for the command; `precision` `f32` or `f64`.
#[derive(FromPyObject)]
#[pyo3(from_item_all)]
pub struct Request<'py> {
    how: String,
    value: f64,
    params: Option<PyReadonlyArray1<'py, f64>>,
    param_offsets: Option<PyReadonlyArray1<'py, u64>>,
    extrapolate: String,
    derivatives: u32,
    backend: String,
    precision: String,
}

/// A ragged batch as the command reads it, solved (see `hermite.Curves`).
#[pyclass(frozen, module = "hermite._hermite")]
pub struct Ragged {
    curves: Curves,
}

impl Ragged {
    /// The library's solved curves (for `ppoly`'s calculus).
    pub(crate) fn solved(&self) -> &Curves {
        &self.curves
    }
}

/// Builds and solves the command's batch: `points` (P, D), `offsets` each spline's first
/// point (the total appended), `ends` one `--end` text for all or one per spline, `knots`
/// a name or per-point values (P,), `tangents` (P, D) explicit slopes.
#[pyfunction]
#[pyo3(signature = (points, offsets, ends, knots, knot_values=None, tangents=None))]
pub fn curves(
    py: Python<'_>,
    points: PyReadonlyArray2<'_, f64>,
    offsets: PyReadonlyArray1<'_, u64>,
    ends: Vec<String>,
    knots: &str,
    knot_values: Option<PyReadonlyArray1<'_, f64>>,
    tangents: Option<PyReadonlyArray2<'_, f64>>,
) -> PyResult<Ragged> {
    let (total, dim) = (points.shape()[0], points.shape()[1]);
    let offsets: Vec<usize> = offsets.as_slice()?.iter().map(|&o| o as usize).collect();
    let ordered = offsets.first() == Some(&0)
        && offsets.last() == Some(&total)
        && offsets.windows(2).all(|w| w[0] < w[1]);
    if !ordered {
        return Err(invalid(format!(
            "offsets must rise strictly from 0, each below the {total} points (the total appended)"
        )));
    }
    let splines = offsets.len().saturating_sub(1);
    if ends.len() != 1 && ends.len() != splines {
        return Err(invalid(format!(
            "{} end conditions for {splines} splines",
            ends.len()
        )));
    }
    let points = points.as_slice()?;
    let knot_values = match &knot_values {
        Some(v) if v.len() != total => {
            return Err(invalid(format!(
                "{} knots for {total} points: knots are one per point",
                v.len()
            )));
        }
        Some(v) => Some(v.as_slice()?),
        None => None,
    };
    let tangents = match &tangents {
        Some(t) if t.shape() != [total, dim] => {
            return Err(invalid(format!(
                "tangents have shape {:?}, expected {:?}",
                t.shape(),
                [total, dim]
            )));
        }
        Some(t) => Some(t.as_slice()?),
        None => None,
    };
    let named = Knots::from_name(knots).map_err(|p| p.to_string());
    py.detach(|| {
        let mut batch = Batch::new(dim)?;
        batch.reserve(splines, total);
        let parse = |text: &str, s: usize| End::parse(text).map_err(|p| Error::spline(s, p));
        let shared = if ends.len() == 1 {
            Some(parse(&ends[0], 0)?)
        } else {
            None
        };
        for s in 0..splines {
            let range = offsets[s]..offsets[s + 1];
            let end = match (tangents, &shared) {
                (Some(t), _) => End::Tangents(t[range.start * dim..range.end * dim].to_vec()),
                (None, Some(e)) => e.clone(),
                (None, None) => parse(&ends[s], s)?,
            };
            let knots = match knot_values {
                Some(v) => Knots::per_point(&v[range.clone()], end.is_closed()),
                None => named.clone().map_err(Error::Invalid)?,
            };
            batch.push(&points[range.start * dim..range.end * dim], end, &knots)?;
        }
        Ok::<_, Error>(hermite::solve(batch))
    })
    .map_err(py_err)
    .map(|curves| Ragged { curves })
}

#[pymethods]
impl Ragged {
    /// Number of splines.
    fn __len__(&self) -> usize {
        self.curves.len()
    }

    /// Coordinates per point.
    #[getter]
    fn dim(&self) -> usize {
        self.curves.dim()
    }

    /// Evaluates the batch as `request` asks (a dict, see [`Request`]). Returns a dict of
    /// NumPy arrays: points, offsets, t (None per segment), derivatives,
    /// second_derivatives; and the backend that evaluated them.
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        request: Request<'py>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let Request {
            how,
            value,
            params,
            param_offsets,
            extrapolate,
            derivatives,
            backend,
            precision,
        } = request;
        let (how, extrapolate, backend) = (how.as_str(), extrapolate.as_str(), backend.as_str());
        let derivatives = Derivatives::from_order(derivatives)
            .ok_or_else(|| invalid(format!("derivatives={derivatives}: expected 0, 1 or 2")))?;
        let sampling = match how {
            "samples" => {
                if !(value >= 0.0 && value <= u32::MAX as f64 && value.fract() == 0.0) {
                    return Err(invalid(format!("samples={value}: expected a whole number")));
                }
                Sampling::per_segment(value as u32)
            }
            "tolerance" => Sampling::Tolerance(value),
            "at" => {
                let (Some(v), Some(o)) = (&params, &param_offsets) else {
                    return Err(invalid("at: parameters and their offsets are needed"));
                };
                let extrapolate = Extrapolate::from_name(extrapolate).ok_or_else(|| {
                    invalid(format!(
                        "extrapolate {extrapolate:?}: expected 'extend', 'clamp' or 'nan'"
                    ))
                })?;
                let offsets = o.as_slice()?.iter().map(|&o| o as usize).collect();
                Sampling::at(
                    Parameters::new(v.as_slice()?.to_vec(), offsets).map_err(py_err)?,
                    extrapolate,
                )
            }
            other => return Err(invalid(format!("unknown sampling {other:?}"))),
        };
        let f64_out = match precision.as_str() {
            "f32" => false,
            "f64" => true,
            other => {
                return Err(invalid(format!(
                    "precision {other:?}: expected 'f32' or 'f64'"
                )));
            }
        };
        let engine = engine(py, backend)?;
        if f64_out && matches!(engine, Engine::Gpu(_)) && backend == "gpu" {
            return Err(invalid(
                "precision='f64' runs on the CPU (f64 shaders are not implemented): use backend='cpu'",
            ));
        }
        let curves = &self.curves;
        let dict = PyDict::new(py);
        // The GPU places tolerance samples itself; its layout is only known afterwards.
        let gpu_samples = match engine {
            Engine::Gpu(gpu) if !f64_out => Some(
                py.detach(|| gpu.evaluate(curves, &sampling, derivatives))
                    .map_err(py_err)?,
            ),
            _ => None,
        };
        let layout = match &gpu_samples {
            Some(s) => s.layout.clone(),
            None => py
                .detach(|| {
                    curves
                        .check_f32()
                        .or_else(|e| if f64_out { Ok(()) } else { Err(e) })?;
                    Layout::new(curves, &sampling, derivatives)
                })
                .map_err(py_err)?,
        };
        let (len, dim) = (layout.len(), layout.dim);
        let starts: Vec<u64> = layout.offsets[..layout.splines()]
            .iter()
            .map(|&o| o as u64)
            .collect();
        dict.set_item("offsets", PyArray1::from_vec(py, starts))?;
        // Each sample's parameter where the command writes `OUT.t.npy`: given parameters
        // and sampling within a tolerance (per segment they follow from the knots).
        match layout.given() {
            Some((parameters, _)) => {
                dict.set_item("t", PyArray1::from_slice(py, parameters.values()))?
            }
            None => dict.set_item("t", py.None())?,
        }
        let arrays = derivatives.arrays();
        if f64_out {
            fill_arrays::<f64>(py, &dict, arrays, [len, dim], |p, d1, d2| {
                cpu::reference_into(curves, &layout, p, d1, d2)
            })?;
        } else {
            fill_arrays::<f32>(
                py,
                &dict,
                arrays,
                [len, dim],
                |p, d1, d2| match &gpu_samples {
                    Some(s) => {
                        p.copy_from_slice(&s.points);
                        if let (Some(o), Some(v)) = (d1, &s.derivatives) {
                            o.copy_from_slice(v);
                        }
                        if let (Some(o), Some(v)) = (d2, &s.second_derivatives) {
                            o.copy_from_slice(v);
                        }
                        Ok(())
                    }
                    None => cpu::evaluate_into(curves, &layout, p, d1, d2),
                },
            )?;
        }
        dict.set_item(
            "backend",
            match engine {
                Engine::Cpu => "cpu".to_string(),
                Engine::Gpu(g) => g.describe(),
            },
        )?;
        Ok(dict)
    }

    /// Compares a float32 evaluation of `samples` per segment (with first and second
    /// derivatives) on `backend` with the f64 reference under the library's tolerance and,
    /// with `tolerance`, measures in f64 how far the polylines sampled within it stray from
    /// the curves. Returns a dict of the comparison.
    #[pyo3(signature = (samples, backend, tolerance=None))]
    fn compare<'py>(
        &self,
        py: Python<'py>,
        samples: u32,
        backend: &str,
        tolerance: Option<f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let engine = engine(py, backend)?;
        let curves = &self.curves;
        let sampling = Sampling::per_segment(samples);
        let evaluate = |sampling: &Sampling, d: Derivatives| match engine {
            Engine::Cpu => cpu::evaluate(curves, sampling, d),
            Engine::Gpu(g) => g.evaluate(curves, sampling, d),
        };
        let (c, distance) = py
            .detach(|| {
                let s = evaluate(&sampling, Derivatives::Second)?;
                let c = hermite::check::compare(curves, &s)?;
                let distance = match tolerance {
                    Some(t) => {
                        let placed = evaluate(&Sampling::Tolerance(t), Derivatives::None)?;
                        Some(hermite::check::polyline_distance(curves, &placed.layout)?)
                    }
                    None => None,
                };
                Ok::<_, Error>((c, distance))
            })
            .map_err(py_err)?;
        let name = match engine {
            Engine::Cpu => "cpu".to_string(),
            Engine::Gpu(g) => g.describe(),
        };
        let d = PyDict::new(py);
        d.set_item("backend", name)?;
        d.set_item("samples", c.samples)?;
        d.set_item("max_abs_error", c.max_abs)?;
        d.set_item("max_relative_error", c.max_rel)?;
        d.set_item("worst_spline", c.worst_spline)?;
        d.set_item("outside", c.failures)?;
        d.set_item("tolerance", hermite::check::F32_TOLERANCE)?;
        if let (Some(t), Some((distance, spline))) = (tolerance, distance) {
            d.set_item("within", t)?;
            d.set_item("max_distance", distance)?;
            d.set_item("farthest_spline", spline)?;
            d.set_item("passed", c.passed() && distance <= t)?;
        } else {
            d.set_item("passed", c.passed())?;
        }
        Ok(d)
    }
}
