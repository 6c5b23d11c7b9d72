//! SciPy's classes: B splines on shared or own knots, their columns grouped into splines
//! of up to 4 coordinates, solved by the library and evaluated into NumPy's memory.

use std::sync::OnceLock;

use numpy::{
    PyArray2, PyArray3, PyArrayMethods, PyReadonlyArray2, PyReadonlyArray3, PyReadwriteArrayDyn,
    PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use rayon::prelude::*;

use hermite::basis::combine;
use hermite::{Batch, Curves, Derivatives, End, Error, Extrapolate, Knots, Layout};
use hermite::{Parameters, Sampling, Side};

use crate::arrays::{Float, check_out};
use crate::engine::{Engine, engine};
use crate::errors::{invalid, py_err};

/// The coordinates per spline for `k` columns: the largest of 4, 3, 2, 1 dividing `k`.
fn group_dim(k: usize) -> usize {
    (1..=4).rev().find(|&d| k.is_multiple_of(d)).unwrap_or(1)
}

/// One end of SciPy's `bc_type` pair: its name and, for `first` and `second`, its values
/// (one row of `k` per batch entry, or one row for all).
type SideSpec<'py> = (String, Option<PyReadonlyArray2<'py, f64>>);

/// A side's values read out of NumPy, so the batch can be built without the GIL.
enum SideData<'a> {
    Natural,
    NotAKnot,
    First(&'a [f64], usize),
    Second(&'a [f64], usize),
}

impl<'a> SideData<'a> {
    fn new(spec: &'a SideSpec<'_>, k: usize, batch: usize) -> PyResult<Self> {
        let values = || -> PyResult<(&'a [f64], usize)> {
            let v = spec
                .1
                .as_ref()
                .ok_or_else(|| invalid(format!("end condition {:?} needs values", spec.0)))?;
            let rows = v.shape()[0];
            if v.shape()[1] != k || (rows != 1 && rows != batch) {
                return Err(invalid(format!(
                    "end condition {:?}: values of shape {:?}, expected (1, {k}) or ({batch}, {k})",
                    spec.0,
                    v.shape()
                )));
            }
            Ok((v.as_slice()?, rows))
        };
        Ok(match spec.0.as_str() {
            "natural" => SideData::Natural,
            "not-a-knot" => SideData::NotAKnot,
            "first" => {
                let (v, r) = values()?;
                SideData::First(v, r)
            }
            "second" => {
                let (v, r) = values()?;
                SideData::Second(v, r)
            }
            other => return Err(invalid(format!("unknown end condition {other:?}"))),
        })
    }

    /// The side of batch entry `b`'s columns `columns`.
    fn side(&self, b: usize, k: usize, columns: std::ops::Range<usize>) -> Side {
        let row = |v: &[f64], rows: usize| {
            let r = if rows == 1 { 0 } else { b };
            v[r * k..][columns.clone()].to_vec()
        };
        match self {
            SideData::Natural => Side::Natural,
            SideData::NotAKnot => Side::NotAKnot,
            SideData::First(v, rows) => Side::First(row(v, *rows)),
            SideData::Second(v, rows) => Side::Second(row(v, *rows)),
        }
    }
}

/// B splines of SciPy's kind, solved: batch entry `b`'s columns are split into `groups`
/// splines of `dim` coordinates (spline `b * groups + g` holds columns `g * dim ..`).
#[pyclass(frozen, module = "hermite._hermite")]
pub struct Spline {
    /// The knots (1 row shared, or B rows of n) and points `(B, n, k)` as the Python layer
    /// holds them (its own copies): every evaluation on shared knots reads the points here.
    x: Py<PyArray2<f64>>,
    y: Py<PyArray3<f64>>,
    batch: usize,
    groups: usize,
    dim: usize,
    /// Nodes per spline (SciPy's n, a periodic spline's closing point included).
    nodes: usize,
    /// Whether every spline has the same knots (one row of `x`).
    shared_knots: bool,
    closed: bool,
    /// The library's splines: made when built, except for columns solved together (then
    /// on first need: the GPU, or parameters per batch entry).
    curves: OnceLock<Curves>,
    /// On shared knots: the slopes node-major, `(B, n, k)`, so that an evaluation's rows
    /// read memory front to back. Solved so when built for the tridiagonal ends; for the
    /// others, with several splines per batch entry, gathered from `curves` on first
    /// evaluation.
    slopes: OnceLock<Py<PyArray3<f64>>>,
}

/// One evaluation: parameters `t` (`rows` of `m`: 1 for all, or one per batch entry).
struct Query<'a> {
    t: &'a [f64],
    rows: usize,
    m: usize,
    extrapolate: Extrapolate,
    derivatives: Derivatives,
}

/// What an evaluation reads: the knots, the points `(B, n, k)`, and the library's splines
/// or the slopes node-major (for several splines per batch entry on shared knots).
struct Data<'a> {
    x: &'a [f64],
    y: &'a [f64],
    curves: Option<&'a Curves>,
    slopes: Option<&'a [f64]>,
}

/// Batch entry `b`'s rows `0..rows` of `source` (`(B, n, k)`) regrouped spline by spline:
/// group g's `rows` points of `d` values at `into[g * rows * d..][..rows * d]`.
fn regroup(source: &[f64], [n, k, d]: [usize; 3], b: usize, rows: usize, into: &mut Vec<f64>) {
    into.resize(k * rows, 0.0);
    for i in 0..rows {
        let row = &source[(b * n + i) * k..][..k];
        for (g, values) in row.chunks_exact(d).enumerate() {
            into[(g * rows + i) * d..][..d].copy_from_slice(values);
        }
    }
}

#[pymethods]
impl Spline {
    /// The slopes dy/dx at every node into `out`, float64 of shape (B, n, k).
    fn slopes(&self, py: Python<'_>, mut out: PyReadwriteArrayDyn<'_, f64>) -> PyResult<()> {
        let (b_count, n, d, g_count) = (self.batch, self.nodes, self.dim, self.groups);
        let k = d * g_count;
        if out.shape() != [b_count, n, k] {
            return Err(invalid(format!(
                "slopes: out has shape {:?}, expected {:?}",
                out.shape(),
                [b_count, n, k]
            )));
        }
        let out = out.as_slice_mut()?;
        if let Some(slopes) = self.slopes.get() {
            out.copy_from_slice(slopes.bind(py).readonly().as_slice()?);
            return Ok(());
        }
        let curves = self.curves(py)?;
        py.detach(|| {
            for b in 0..b_count {
                for g in 0..g_count {
                    let m = curves.slopes(b * g_count + g);
                    for i in 0..n {
                        out[(b * n + i) * k + g * d..][..d].copy_from_slice(&m[i * d..][..d]);
                    }
                }
            }
        });
        Ok(())
    }

    /// Evaluates every spline at `t` (shape (1, m): the same m parameters for all, or
    /// (B, m): each batch entry its own) into `out` (float64 or float32, shape (B, m, k)),
    /// the `nu`-th derivative (0, 1 or 2); outside the knots `extrapolate` (`'extend'` or
    /// `'nan'`) decides, periodic splines wrap.
    #[pyo3(signature = (t, nu, extrapolate, out, backend))]
    fn eval(
        &self,
        py: Python<'_>,
        t: PyReadonlyArray2<'_, f64>,
        nu: u32,
        extrapolate: &str,
        out: &Bound<'_, PyAny>,
        backend: &str,
    ) -> PyResult<()> {
        let derivatives = Derivatives::from_order(nu)
            .ok_or_else(|| invalid(format!("nu={nu}: hermite evaluates nu = 0, 1 or 2")))?;
        let extrapolate = match extrapolate {
            "extend" => Extrapolate::Extend,
            "nan" => Extrapolate::Nan,
            other => return Err(invalid(format!("extrapolate {other:?}"))),
        };
        let (rows, m) = (t.shape()[0], t.shape()[1]);
        if rows != 1 && rows != self.batch {
            return Err(invalid(format!(
                "t has {rows} rows for {} splines",
                self.batch
            )));
        }
        let shape = [self.batch, m, self.dim * self.groups];
        let q = Query {
            t: t.as_slice()?,
            rows,
            m,
            extrapolate,
            derivatives,
        };
        let mut engine = engine(py, backend)?;
        let f64_out = out.extract::<PyReadwriteArrayDyn<'_, f64>>().is_ok();
        if f64_out {
            if matches!(engine, Engine::Gpu(_)) && backend == "gpu" {
                return Err(invalid(
                    "backend='gpu' evaluates in float32: use dtype=numpy.float32, or backend='cpu' for float64",
                ));
            }
            engine = Engine::Cpu;
        }
        let (x, y) = (self.x.bind(py).readonly(), self.y.bind(py).readonly());
        let node_major =
            self.shared(&q, engine) && (self.groups > 1 || self.slopes.get().is_some());
        let slopes = match node_major {
            true => Some(self.node_slopes(py)?.bind(py).readonly()),
            false => None,
        };
        let data = Data {
            x: x.as_slice()?,
            y: y.as_slice()?,
            curves: match node_major {
                true => None,
                false => Some(self.curves(py)?),
            },
            slopes: slopes.as_ref().map(|s| s.as_slice()).transpose()?,
        };
        self.eval_out::<f64>(py, &q, engine, &data, out, &shape)
            .or_else(|| self.eval_out::<f32>(py, &q, engine, &data, out, &shape))
            .unwrap_or_else(|| {
                Err(pyo3::exceptions::PyTypeError::new_err(
                    "out must be a writeable C-contiguous float64 or float32 array",
                ))
            })
    }
}

impl Spline {
    /// Whether `q` evaluates on shared knots at one row of parameters on the CPU.
    fn shared(&self, q: &Query<'_>, engine: Engine) -> bool {
        self.shared_knots && q.rows == 1 && matches!(engine, Engine::Cpu)
    }

    /// The library's splines, made from the points and the slopes solved by columns when
    /// they were not made when built.
    fn curves(&self, py: Python<'_>) -> PyResult<&Curves> {
        if let Some(c) = self.curves.get() {
            return Ok(c);
        }
        let (x, y) = (self.x.bind(py).readonly(), self.y.bind(py).readonly());
        let slopes = self.slopes.get().expect("slopes solved by columns");
        let slopes = slopes.bind(py).readonly();
        let (x, y, slopes) = (x.as_slice()?, y.as_slice()?, slopes.as_slice()?);
        let (b_count, n, d) = (self.batch, self.nodes, self.dim);
        let k = d * self.groups;
        let curves = py
            .detach(|| {
                let mut batch = Batch::new(d)?;
                let (mut points, mut tangents) = (Vec::new(), Vec::new());
                let knots = Knots::Explicit(x[..n].to_vec());
                for b in 0..b_count {
                    regroup(y, [n, k, d], b, n, &mut points);
                    regroup(slopes, [n, k, d], b, n, &mut tangents);
                    for g in 0..self.groups {
                        let end = End::Tangents(tangents[g * n * d..][..n * d].to_vec());
                        batch.push(&points[g * n * d..][..n * d], end, &knots)?;
                    }
                }
                Ok::<_, Error>(hermite::solve(batch))
            })
            .map_err(py_err)?;
        Ok(self.curves.get_or_init(|| curves))
    }

    /// The slopes node-major, `(B, n, k)`: solved so, or gathered from the library's
    /// splines on first use.
    fn node_slopes(&self, py: Python<'_>) -> PyResult<&Py<PyArray3<f64>>> {
        if let Some(s) = self.slopes.get() {
            return Ok(s);
        }
        let curves = self.curves(py)?;
        let (n, d, groups) = (self.nodes, self.dim, self.groups);
        let k = d * groups;
        let array = PyArray3::<f64>::zeros(py, [self.batch, n, k], false);
        {
            let mut out = array.readwrite();
            let out = out.as_slice_mut()?;
            py.detach(|| {
                out.par_chunks_mut(k).enumerate().for_each(|(r, values)| {
                    let (b, i) = (r / n, r % n);
                    for (g, v) in values.chunks_exact_mut(d).enumerate() {
                        v.copy_from_slice(&curves.slopes(b * groups + g)[i * d..][..d]);
                    }
                })
            });
        }
        Ok(self.slopes.get_or_init(|| array.unbind()))
    }

    /// Evaluates into `out` when it is an array of `T` (None when it is not), checking
    /// its shape.
    fn eval_out<T: Float + numpy::Element>(
        &self,
        py: Python<'_>,
        q: &Query<'_>,
        engine: Engine,
        data: &Data<'_>,
        out: &Bound<'_, PyAny>,
        shape: &[usize],
    ) -> Option<PyResult<()>> {
        let mut out = out.extract::<PyReadwriteArrayDyn<'_, T>>().ok()?;
        let mut eval = || {
            check_out(out.shape(), shape)?;
            let out = out.as_slice_mut()?;
            py.detach(|| self.eval_into(q, engine, data, out))
                .map_err(py_err)
        };
        Some(eval())
    }

    fn eval_into<T: Float>(
        &self,
        q: &Query<'_>,
        engine: Engine,
        data: &Data<'_>,
        out: &mut [T],
    ) -> hermite::Result<()> {
        if self.shared(q, engine) {
            self.eval_shared(q, data, out);
            return Ok(());
        }
        let curves = data.curves.expect("the library's splines");
        if self.groups == 1 && matches!(engine, Engine::Cpu) {
            self.eval_own(q, curves, out);
            return Ok(());
        }
        let m = q.m;
        let splines = curves.len();
        let mut values = Vec::with_capacity(splines * m);
        for s in 0..splines {
            let row = if q.rows == 1 { 0 } else { s / self.groups };
            values.extend_from_slice(&q.t[row * m..][..m]);
        }
        let offsets = (0..=splines).map(|s| s * m).collect();
        let sampling = Sampling::at(Parameters::new(values, offsets)?, q.extrapolate);
        let layout = Layout::new(curves, &sampling, q.derivatives)?;
        let floats = layout.floats();
        let nu = q.derivatives.order();
        let direct = self.groups == 1;
        // The orders not asked for go to scratch memory; the one asked for straight into
        // `out` when each batch entry is one spline (its samples then lie as `out` does).
        let mut scratch: [Vec<T>; 3] = std::array::from_fn(|order| {
            if order as u32 > nu || (direct && order as u32 == nu) {
                Vec::new()
            } else {
                vec![T::default(); floats]
            }
        });
        let [p, d1, d2] = &mut scratch;
        {
            let mut arrays: [Option<&mut [T]>; 3] = [
                Some(p.as_mut_slice()),
                (nu >= 1).then_some(d1.as_mut_slice()),
                (nu >= 2).then_some(d2.as_mut_slice()),
            ];
            if direct {
                arrays[nu as usize] = Some(&mut *out);
            }
            let [p, d1, d2] = arrays;
            T::evaluate(curves, &layout, engine, p.expect("points"), d1, d2)?;
        }
        if !direct {
            let src = &scratch[nu as usize];
            let (d, g_count) = (self.dim, self.groups);
            let k = d * g_count;
            for b in 0..self.batch {
                for g in 0..g_count {
                    let s = b * g_count + g;
                    for i in 0..m {
                        out[(b * m + i) * k + g * d..][..d]
                            .copy_from_slice(&src[(s * m + i) * d..][..d]);
                    }
                }
            }
        }
        Ok(())
    }
}

/// One output row of `width` values per node: at a parameter's weights on its segment
/// `k`'s `p_k`, `m_k`, `m_{k+1}`, `p_{k+1}` (None: NaN), from node-major `points` and
/// `slopes`.
fn row<T: Float>(
    points: &[f64],
    slopes: &[f64],
    width: usize,
    values: &mut [T],
    (k, w): (usize, Option<[f64; 4]>),
) {
    let Some(w) = w else {
        values.fill(T::from_f64(f64::NAN));
        return;
    };
    let (p0, p1) = points[k * width..][..2 * width].split_at(width);
    let (m0, m1) = slopes[k * width..][..2 * width].split_at(width);
    for ((((v, a), b), c), d) in values.iter_mut().zip(p0).zip(m0).zip(m1).zip(p1) {
        *v = T::from_f64(combine(w, *a, *b, *c, *d));
    }
}

/// The rows of one spline of `D` coordinates (its `points` and `slopes` one per node), one
/// row per placed parameter.
fn spline_rows<T: Float, const D: usize>(
    points: &[f64],
    slopes: &[f64],
    placed: &[(usize, Option<[f64; 4]>)],
    rows: &mut [T],
) {
    let (p, _) = points.as_chunks::<D>();
    let (m, _) = slopes.as_chunks::<D>();
    let (rows, _) = rows.as_chunks_mut::<D>();
    for (out, &(k, w)) in rows.iter_mut().zip(placed) {
        *out = match w {
            None => [T::from_f64(f64::NAN); D],
            Some(w) => {
                let (p0, p1, m0, m1) = (&p[k], &p[k + 1], &m[k], &m[k + 1]);
                std::array::from_fn(|c| T::from_f64(combine(w, p0[c], m0[c], m1[c], p1[c])))
            }
        };
    }
}

impl Spline {
    /// Every spline on the same knots at the same parameters (SciPy's one `x`, and a `t`
    /// for all): each parameter's segment and bases are found once, then each output row
    /// (one parameter of one batch entry, all its columns) is written in place, in f64
    /// and rounded to `T` (the library's Hermite form, its weights formed per parameter).
    /// One spline per batch entry, each on its own knots (the library's splines), on the
    /// CPU: each entry's rows written in place as on shared knots, its parameters' segments
    /// and weights found per entry.
    fn eval_own<T: Float>(&self, q: &Query<'_>, curves: &Curves, out: &mut [T]) {
        let (m, d) = (q.m, self.dim);
        if out.is_empty() {
            return;
        }
        out.par_chunks_mut(m * d)
            .enumerate()
            .for_each_init(Vec::new, |placed, (b, rows)| {
                let row = if q.rows == 1 { 0 } else { b };
                let x = curves.knots(b);
                placed.clear();
                placed.extend(q.t[row * m..][..m].iter().map(|&t| self.weights(q, x, t)));
                let (p, s) = (curves.points(b), curves.slopes(b));
                match d {
                    1 => spline_rows::<T, 1>(p, s, placed, rows),
                    2 => spline_rows::<T, 2>(p, s, placed, rows),
                    3 => spline_rows::<T, 3>(p, s, placed, rows),
                    _ => spline_rows::<T, 4>(p, s, placed, rows),
                }
            });
    }

    /// Parameter `t`'s segment on knots `x` and the weights of the segment's end points
    /// and slopes (dy/dx): the bases, the slopes' scaled by h, all over h^nu (None: NaN).
    fn weights(&self, q: &Query<'_>, x: &[f64], t: f64) -> (usize, Option<[f64; 4]>) {
        use hermite::basis::{bases, bases_d1, bases_d2};
        let Some(t) = q.extrapolate.place(x, self.closed, t) else {
            return (0, None);
        };
        let k = hermite::segment_of(x, t);
        let h = x[k + 1] - x[k];
        let u = (t - x[k]) / h;
        let (w, scale) = match q.derivatives.order() {
            0 => (bases(u), 1.0),
            1 => (bases_d1(u), h),
            _ => (bases_d2(u), h * h),
        };
        let w = [
            w[0] / scale,
            w[1] * h / scale,
            w[2] * h / scale,
            w[3] / scale,
        ];
        (k, Some(w))
    }

    fn eval_shared<T: Float>(&self, q: &Query<'_>, data: &Data<'_>, out: &mut [T]) {
        let n = self.nodes;
        let x = &data.x[..n];
        let placed: Vec<(usize, Option<[f64; 4]>)> =
            q.t.iter().map(|&t| self.weights(q, x, t)).collect();
        let (d, groups, m) = (self.dim, self.groups, q.m);
        let k_all = d * groups;
        if out.is_empty() {
            return;
        }
        if groups == 1 {
            // One task per batch entry (its m rows), one spline: its nodes lie as the
            // library's do, in the points given and the slopes solved by columns, or in
            // the library's splines.
            let nodes = n * k_all;
            out.par_chunks_mut(m * k_all)
                .enumerate()
                .for_each(|(b, rows)| {
                    let (p, m) = match (data.slopes, data.curves) {
                        (Some(s), _) => (&data.y[b * nodes..][..nodes], &s[b * nodes..][..nodes]),
                        (None, c) => {
                            let c = c.expect("the library's splines");
                            (c.points(b), c.slopes(b))
                        }
                    };
                    match d {
                        1 => spline_rows::<T, 1>(p, m, &placed, rows),
                        2 => spline_rows::<T, 2>(p, m, &placed, rows),
                        3 => spline_rows::<T, 3>(p, m, &placed, rows),
                        _ => spline_rows::<T, 4>(p, m, &placed, rows),
                    }
                });
        } else {
            let slopes = data.slopes.expect("the slopes node-major");
            // One task per output row, reading two node rows front to back.
            out.par_chunks_mut(k_all)
                .enumerate()
                .with_min_len(4)
                .for_each(|(r, values)| {
                    let b = r / m;
                    let nodes = b * n * k_all..(b + 1) * n * k_all;
                    row(
                        &data.y[nodes.clone()],
                        &slopes[nodes],
                        k_all,
                        values,
                        placed[r % m],
                    );
                });
        }
    }
}

/// Solves B splines of SciPy's kind. `x` has 1 or B rows of n knots; `y` (B, n, k).
/// `rule`: `natural`, `not-a-knot`, `periodic` (y's last row repeats its first),
/// `pchip`, `akima`, `makima`, `tangents` (with `tangents`, shaped as `y`) or `pair`
/// (with `sides`).
#[pyfunction]
#[pyo3(signature = (x, y, rule, sides=None, tangents=None))]
pub fn spline(
    py: Python<'_>,
    x: PyReadonlyArray2<'_, f64>,
    y: PyReadonlyArray3<'_, f64>,
    rule: &str,
    sides: Option<(SideSpec<'_>, SideSpec<'_>)>,
    tangents: Option<PyReadonlyArray3<'_, f64>>,
) -> PyResult<Spline> {
    let [b_count, n, k] = [y.shape()[0], y.shape()[1], y.shape()[2]];
    let (x_rows, x_len) = (x.shape()[0], x.shape()[1]);
    if x_len != n || (x_rows != 1 && x_rows != b_count) {
        return Err(invalid(format!(
            "x has shape {:?} for y of shape {:?}",
            x.shape(),
            y.shape()
        )));
    }
    if k == 0 {
        return Err(invalid("y has no values per point"));
    }
    let tangents = match &tangents {
        Some(t) if t.shape() != [b_count, n, k] => {
            return Err(invalid(format!(
                "dydx has shape {:?}, expected {:?}",
                t.shape(),
                [b_count, n, k]
            )));
        }
        Some(t) => Some(t.as_slice()?),
        None => None,
    };
    if rule == "tangents" && tangents.is_none() {
        return Err(invalid("tangents: dydx is missing"));
    }
    let sides = match &sides {
        Some((a, b)) => Some((SideData::new(a, k, b_count)?, SideData::new(b, k, b_count)?)),
        None if rule == "pair" => return Err(invalid("pair: the two sides are missing")),
        None => None,
    };
    let end = match rule {
        "natural" => End::Natural,
        "not-a-knot" => End::NotAKnot,
        "periodic" => End::Periodic,
        "pchip" => End::Pchip,
        "akima" => End::Akima,
        "makima" => End::Makima,
        "tangents" | "pair" => End::Natural,
        other => return Err(invalid(format!("unknown rule {other:?}"))),
    };
    let closed = rule == "periodic";
    let d = group_dim(k);
    let groups = k / d;
    let points_per = if closed { n.saturating_sub(1) } else { n };
    // Name the batch entry, not the internal spline of its columns.
    let entry = |b: usize| {
        move |e| match e {
            Error::Spline { problem, .. } => Error::spline(b, problem),
            other => other,
        }
    };
    let spline = Spline {
        x: (*x).clone().unbind(),
        y: (*y).clone().unbind(),
        batch: b_count,
        groups,
        dim: d,
        nodes: n,
        shared_knots: x_rows == 1,
        closed,
        curves: OnceLock::new(),
        slopes: OnceLock::new(),
    };
    let (x, y) = (x.as_slice()?, y.as_slice()?);
    if x_rows == 1 && matches!(rule, "natural" | "not-a-knot" | "pair") {
        // Every column on one row of knots: each batch entry's solved together, row by
        // row, with no copy into the library's batch.
        // NumPy's memory, so that its huge-page advice spares most page faults.
        let array = PyArray3::<f64>::zeros(py, [b_count, n, k], false);
        let mut rw = array.readwrite();
        let slopes = rw.as_slice_mut()?;
        py.detach(|| {
            let solved: Vec<_> = slopes
                .par_chunks_mut(n * k)
                .enumerate()
                .map(|(b, out)| {
                    let end = match &sides {
                        Some((start, stop)) => End::Pair {
                            start: start.side(b, k, 0..k),
                            end: stop.side(b, k, 0..k),
                        },
                        None => end.clone(),
                    };
                    hermite::solve_columns(&end, x, &y[b * n * k..][..n * k], k, out)
                        .map_err(entry(b))
                })
                .collect();
            // The first refusal in batch order, as the library's solve would give.
            solved.into_iter().find_map(Result::err).map_or(Ok(()), Err)
        })
        .map_err(py_err)?;
        drop(rw);
        let _ = spline.slopes.set(array.unbind());
        return Ok(spline);
    }
    let curves = py
        .detach(|| {
            let mut batch = Batch::new(d)?;
            let (mut grouped, mut grouped_tangents) = (Vec::new(), Vec::new());
            for b in 0..b_count {
                let row = if x_rows == 1 { 0 } else { b };
                let knots = Knots::Explicit(x[row * n..][..n].to_vec());
                if groups > 1 {
                    regroup(y, [n, k, d], b, points_per, &mut grouped);
                }
                if let Some(t) = tangents {
                    regroup(t, [n, k, d], b, n, &mut grouped_tangents);
                }
                for g in 0..groups {
                    let end = match (rule, &sides) {
                        ("tangents", _) => {
                            End::Tangents(grouped_tangents[g * n * d..][..n * d].to_vec())
                        }
                        ("pair", Some((start, stop))) => End::Pair {
                            start: start.side(b, k, g * d..(g + 1) * d),
                            end: stop.side(b, k, g * d..(g + 1) * d),
                        },
                        _ => end.clone(),
                    };
                    let points = if groups == 1 {
                        &y[b * n * k..][..points_per * k]
                    } else {
                        &grouped[g * points_per * d..][..points_per * d]
                    };
                    batch.push(points, end, &knots).map_err(entry(b))?;
                }
            }
            Ok::<_, Error>(hermite::solve(batch))
        })
        .map_err(py_err)?;
    let _ = spline.curves.set(curves);
    Ok(spline)
}
