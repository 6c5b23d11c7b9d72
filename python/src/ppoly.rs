//! `PPoly`'s calculus: B piecewise polynomials in SciPy's layout, `c` of shape
//! `(B, k, m, n)` and `x` of shape `(B, m + 1)`, handed to the library's [`hermite::PPoly`]
//! one batch entry at a time on rayon's threads, with the GIL released. Errors name the
//! batch entry.

use numpy::{
    PyArray1, PyArray4, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyReadonlyArray4,
    PyReadwriteArray2, PyReadwriteArray3, PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use rayon::prelude::*;

use hermite::ppoly::entry;
use hermite::{Error, PPoly};

use crate::curves::Ragged;
use crate::errors::{invalid, py_err};

/// Ragged roots: all values, and the offsets of each polynomial's (or spline's) first.
type RaggedPair<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<u64>>);

/// The batch read out of NumPy: entry `b`'s piecewise polynomial.
struct Polys<'a> {
    c: &'a [f64],
    x: &'a [f64],
    shape: [usize; 4],
}

impl<'a> Polys<'a> {
    fn new(c: &'a PyReadonlyArray4<'_, f64>, x: &'a PyReadonlyArray2<'_, f64>) -> PyResult<Self> {
        let s = c.shape();
        let shape = [s[0], s[1], s[2], s[3]];
        if x.shape() != [shape[0], shape[2] + 1] {
            return Err(invalid(format!(
                "x has shape {:?} for c of shape {:?}",
                x.shape(),
                shape
            )));
        }
        Ok(Polys {
            c: c.as_slice()?,
            x: x.as_slice()?,
            shape,
        })
    }

    fn entry(&self, b: usize) -> hermite::Result<PPoly> {
        let [_, k, m, n] = self.shape;
        PPoly::new(
            self.c[b * k * m * n..][..k * m * n].to_vec(),
            self.x[b * (m + 1)..][..m + 1].to_vec(),
            k,
            n,
        )
        .map_err(|e| entry(b, e))
    }

    fn batch(&self) -> usize {
        self.shape[0]
    }

    /// `f` for every entry, in parallel; the first refusal in batch order.
    fn each<T: Send>(
        &self,
        f: impl Fn(usize, PPoly) -> hermite::Result<T> + Sync,
    ) -> hermite::Result<Vec<T>> {
        let results: Vec<hermite::Result<T>> = (0..self.batch())
            .into_par_iter()
            .map(|b| self.entry(b).and_then(|p| f(b, p)))
            .collect();
        results.into_iter().collect()
    }
}

/// The coefficients of B piecewise polynomials as one `(B, k, m, n)` array.
fn stack<'py>(py: Python<'py>, polys: &[PPoly], n: usize) -> PyResult<Bound<'py, PyArray4<f64>>> {
    let k = polys.first().map_or(1, PPoly::order);
    let m = polys.first().map_or(0, PPoly::intervals);
    let mut all = Vec::with_capacity(polys.len() * k * m * n);
    for p in polys {
        all.extend_from_slice(p.coefficients());
    }
    PyArray1::from_vec(py, all).reshape([polys.len(), k, m, n])
}

/// Evaluates the `nu`-th derivative at `t` (`(1, r)`: the same points for all, or `(B, r)`)
/// into `out` (`(B, r, n)`); outside the breakpoints `extrapolate` decides (else NaN).
#[pyfunction]
pub fn ppoly_eval(
    py: Python<'_>,
    c: PyReadonlyArray4<'_, f64>,
    x: PyReadonlyArray2<'_, f64>,
    t: PyReadonlyArray2<'_, f64>,
    nu: usize,
    extrapolate: bool,
    mut out: PyReadwriteArray3<'_, f64>,
) -> PyResult<()> {
    let polys = Polys::new(&c, &x)?;
    let [batch, _, _, n] = polys.shape;
    let (rows, r) = (t.shape()[0], t.shape()[1]);
    if (rows != 1 && rows != batch) || out.shape() != [batch, r, n] {
        return Err(invalid(format!(
            "t of shape {:?} and out of shape {:?} for {batch} polynomials of {n} columns",
            t.shape(),
            out.shape()
        )));
    }
    let t = t.as_slice()?;
    let out = out.as_slice_mut()?;
    py.detach(|| {
        let chunks: Vec<&mut [f64]> = out.chunks_mut((r * n).max(1)).collect();
        let results: Vec<hermite::Result<()>> = chunks
            .into_par_iter()
            .enumerate()
            .map(|(b, rows_out)| {
                let p = polys.entry(b)?;
                let row = if rows == 1 { 0 } else { b };
                p.eval(&t[row * r..][..r], nu, extrapolate, rows_out)
                    .map_err(|e| entry(b, e))
            })
            .collect();
        results.into_iter().collect::<hermite::Result<()>>()
    })
    .map_err(py_err)
}

/// The `nu`-th derivative (`nu > 0`) or antiderivative (`nu < 0`) coefficients,
/// `(B, k', m, n)`.
#[pyfunction]
pub fn ppoly_derivative<'py>(
    py: Python<'py>,
    c: PyReadonlyArray4<'py, f64>,
    x: PyReadonlyArray2<'py, f64>,
    nu: i64,
) -> PyResult<Bound<'py, PyArray4<f64>>> {
    let polys = Polys::new(&c, &x)?;
    let n = polys.shape[3];
    let out = py
        .detach(|| {
            polys.each(|_, p| {
                Ok(if nu >= 0 {
                    p.derivative(nu as usize)
                } else {
                    p.antiderivative(nu.unsigned_abs() as usize)
                })
            })
        })
        .map_err(py_err)?;
    stack(py, &out, n)
}

/// The integrals from `a[b]` to `b[b]` (B values each) into `out` (`(B, n)`);
/// `extrapolate`: `'true'`, `'false'` or `'periodic'`.
#[pyfunction]
pub fn ppoly_integrate(
    py: Python<'_>,
    c: PyReadonlyArray4<'_, f64>,
    x: PyReadonlyArray2<'_, f64>,
    a: PyReadonlyArray1<'_, f64>,
    b: PyReadonlyArray1<'_, f64>,
    extrapolate: &str,
    mut out: PyReadwriteArray2<'_, f64>,
) -> PyResult<()> {
    let polys = Polys::new(&c, &x)?;
    let [batch, _, _, n] = polys.shape;
    if a.len() != batch || b.len() != batch || out.shape() != [batch, n] {
        return Err(invalid(format!(
            "integrate: a ({}), b ({}) and out {:?} for {batch} polynomials of {n} columns",
            a.len(),
            b.len(),
            out.shape()
        )));
    }
    let mode = match extrapolate {
        "true" => Some(true),
        "false" => Some(false),
        "periodic" => None,
        other => return Err(invalid(format!("extrapolate={other:?}"))),
    };
    let (a, b) = (a.as_slice()?, b.as_slice()?);
    let out = out.as_slice_mut()?;
    py.detach(|| {
        let values = polys.each(|e, p| {
            let mut v = vec![0.0; n];
            match mode {
                Some(ext) => p.integrate(a[e], b[e], ext, &mut v),
                None => p.integrate_periodic(a[e], b[e], &mut v),
            }
            .map_err(|err| entry(e, err))?;
            Ok(v)
        })?;
        for (o, v) in out.chunks_mut(n.max(1)).zip(values) {
            o.copy_from_slice(&v);
        }
        Ok::<_, Error>(())
    })
    .map_err(py_err)
}

/// The real solutions of `p = y[b]`, ragged: `(values, offsets)`, offsets `B * n + 1`
/// (entry `b`'s column `j` at `offsets[b * n + j]`).
#[pyfunction]
pub fn ppoly_solve<'py>(
    py: Python<'py>,
    c: PyReadonlyArray4<'py, f64>,
    x: PyReadonlyArray2<'py, f64>,
    y: PyReadonlyArray1<'py, f64>,
    discontinuity: bool,
    extrapolate: bool,
) -> PyResult<RaggedPair<'py>> {
    let polys = Polys::new(&c, &x)?;
    if y.len() != polys.batch() {
        return Err(invalid(format!(
            "solve: {} values of y for {} polynomials",
            y.len(),
            polys.batch()
        )));
    }
    let y = y.as_slice()?;
    let (values, offsets) = py
        .detach(|| {
            let roots = polys.each(|b, p| Ok(p.solve(y[b], discontinuity, extrapolate)))?;
            let mut values = Vec::new();
            let mut offsets = vec![0u64];
            for r in roots {
                for j in 0..r.offsets.len() - 1 {
                    values.extend_from_slice(r.of(j));
                    offsets.push(values.len() as u64);
                }
            }
            Ok::<_, Error>((values, offsets))
        })
        .map_err(py_err)?;
    Ok((
        PyArray1::from_vec(py, values),
        PyArray1::from_vec(py, offsets),
    ))
}

/// Every spline's arc length (`Curves::lengths`).
#[pyfunction]
pub fn curves_lengths<'py>(py: Python<'py>, r: &Ragged) -> Bound<'py, PyArray1<f64>> {
    let lengths = py.detach(|| r.solved().lengths());
    PyArray1::from_vec(py, lengths)
}

/// Each spline's integral over the knot parameter from `a[s]` to `b[s]`, `(S, D)`.
#[pyfunction]
pub fn curves_integrate<'py>(
    py: Python<'py>,
    r: &Ragged,
    a: PyReadonlyArray1<'py, f64>,
    b: PyReadonlyArray1<'py, f64>,
) -> PyResult<Bound<'py, numpy::PyArray2<f64>>> {
    let curves = r.solved();
    let (s_count, dim) = (curves.len(), curves.dim());
    if a.len() != s_count || b.len() != s_count {
        return Err(invalid(format!(
            "integrate: a ({}) and b ({}) for {s_count} splines",
            a.len(),
            b.len()
        )));
    }
    let (a, b) = (a.as_slice()?, b.as_slice()?);
    let values = py
        .detach(|| {
            let rows: Vec<hermite::Result<Vec<f64>>> = (0..s_count)
                .into_par_iter()
                .map(|s| curves.integrate(s, a[s], b[s]))
                .collect();
            rows.into_iter()
                .collect::<hermite::Result<Vec<_>>>()
                .map(|rows| rows.concat())
        })
        .map_err(py_err)?;
    PyArray1::from_vec(py, values).reshape([s_count, dim])
}

/// Where each spline's coordinate `dim` equals `value[s]`, within its knots: ragged
/// `(values, offsets)`, offsets `S + 1`.
#[pyfunction]
pub fn curves_roots<'py>(
    py: Python<'py>,
    r: &Ragged,
    value: PyReadonlyArray1<'py, f64>,
    dim: usize,
) -> PyResult<RaggedPair<'py>> {
    let curves = r.solved();
    let s_count = curves.len();
    if value.len() != s_count {
        return Err(invalid(format!(
            "roots: {} values for {s_count} splines",
            value.len()
        )));
    }
    let value = value.as_slice()?;
    let (values, offsets) = py
        .detach(|| {
            let each: Vec<hermite::Result<Vec<f64>>> = (0..s_count)
                .into_par_iter()
                .map(|s| curves.roots(s, value[s], dim))
                .collect();
            let mut values = Vec::new();
            let mut offsets = vec![0u64];
            for r in each {
                values.extend_from_slice(&r?);
                offsets.push(values.len() as u64);
            }
            Ok::<_, Error>((values, offsets))
        })
        .map_err(py_err)?;
    Ok((
        PyArray1::from_vec(py, values),
        PyArray1::from_vec(py, offsets),
    ))
}
