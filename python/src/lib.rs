//! `hermite._hermite`: the Rust half of the Python package. The pure-Python layer
//! (`hermite/__init__.py`) checks and shapes the arguments; the functions here read
//! C-contiguous NumPy arrays in place, solve and evaluate with the GIL released, and write
//! into arrays NumPy allocated.

use std::sync::OnceLock;

use numpy::{
    PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2, PyReadonlyArray3,
    PyReadwriteArrayDyn, PyUntypedArrayMethods,
};
use pyo3::exceptions::{PyMemoryError, PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use hermite::basis::combine;
use hermite::cpu;
use hermite::gpu::{Gpu, GpuOptions};
use hermite::{Batch, Curves, Derivatives, End, Error, Knots, Layout, Samples, Sampling, Side};
use hermite::{Extrapolate, Parameters};

/// The library's one-line message as the Python exception that fits it.
fn py_err(e: Error) -> PyErr {
    let message = e.to_string();
    match e {
        Error::TooLarge { .. } => PyMemoryError::new_err(message),
        Error::Io { .. } => PyOSError::new_err(message),
        Error::NoAdapter(_) | Error::Gpu { .. } => PyRuntimeError::new_err(message),
        _ => PyValueError::new_err(message),
    }
}

/// A `ValueError` with `message`.
fn invalid(message: impl Into<String>) -> PyErr {
    PyValueError::new_err(message.into())
}

/// Where an evaluation runs.
#[derive(Clone, Copy)]
enum Engine {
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
fn engine(py: Python<'_>, backend: &str) -> PyResult<Engine> {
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
struct Spline {
    curves: Curves,
    batch: usize,
    groups: usize,
    dim: usize,
    /// Nodes per spline (SciPy's n, a periodic spline's closing point included).
    nodes: usize,
    /// Whether every spline has the same knots (one row of `x`).
    shared_knots: bool,
    /// For several splines per batch entry: points and slopes node-major, `(B, n, k)`
    /// each, made on the first evaluation on shared knots so that its rows read memory
    /// front to back.
    node_major: OnceLock<(Vec<f64>, Vec<f64>)>,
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
        let curves = &self.curves;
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
        let t = t.as_slice()?;
        let engine = engine(py, backend)?;
        if let Ok(mut out) = out.extract::<PyReadwriteArrayDyn<'_, f64>>() {
            check_out(out.shape(), &shape)?;
            if matches!(engine, Engine::Gpu(_)) && backend == "gpu" {
                return Err(invalid(
                    "backend='gpu' evaluates in float32: use dtype=numpy.float32, or backend='cpu' for float64",
                ));
            }
            let out = out.as_slice_mut()?;
            py.detach(|| self.eval_into(t, rows, m, extrapolate, derivatives, Engine::Cpu, out))
                .map_err(py_err)
        } else if let Ok(mut out) = out.extract::<PyReadwriteArrayDyn<'_, f32>>() {
            check_out(out.shape(), &shape)?;
            let out = out.as_slice_mut()?;
            py.detach(|| self.eval_into(t, rows, m, extrapolate, derivatives, engine, out))
                .map_err(py_err)
        } else {
            Err(pyo3::exceptions::PyTypeError::new_err(
                "out must be a writeable C-contiguous float64 or float32 array",
            ))
        }
    }
}

fn check_out(found: &[usize], expected: &[usize]) -> PyResult<()> {
    if found != expected {
        return Err(invalid(format!(
            "out has shape {found:?}, expected {expected:?}"
        )));
    }
    Ok(())
}

/// A number the evaluators write: f64 (the reference) or f32 (the fast path or the GPU).
trait Float: Copy + Default + Send + Sync + 'static {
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

impl Spline {
    #[allow(clippy::too_many_arguments)]
    fn eval_into<T: Float>(
        &self,
        t: &[f64],
        rows: usize,
        m: usize,
        extrapolate: Extrapolate,
        derivatives: Derivatives,
        engine: Engine,
        out: &mut [T],
    ) -> hermite::Result<()> {
        if self.shared_knots && rows == 1 && matches!(engine, Engine::Cpu) {
            self.eval_shared(t, extrapolate, derivatives.order(), out);
            return Ok(());
        }
        let splines = self.curves.len();
        let mut values = Vec::with_capacity(splines * m);
        for s in 0..splines {
            let row = if rows == 1 { 0 } else { s / self.groups };
            values.extend_from_slice(&t[row * m..][..m]);
        }
        let offsets = (0..=splines).map(|s| s * m).collect();
        let sampling = Sampling::at(Parameters::new(values, offsets)?, extrapolate);
        let layout = Layout::new(&self.curves, &sampling, derivatives)?;
        let floats = layout.floats();
        let nu = derivatives.order();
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
            T::evaluate(&self.curves, &layout, engine, p.expect("points"), d1, d2)?;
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
    let (p0, p1) = (
        &points[k * width..][..width],
        &points[(k + 1) * width..][..width],
    );
    let (m0, m1) = (
        &slopes[k * width..][..width],
        &slopes[(k + 1) * width..][..width],
    );
    for (c, v) in values.iter_mut().enumerate() {
        *v = T::from_f64(combine(w, p0[c], m0[c], m1[c], p1[c]));
    }
}

impl Spline {
    /// Every spline on the same knots at the same parameters (SciPy's one `x`, and a `t`
    /// for all): each parameter's segment and bases are found once, then each output row
    /// (one parameter of one batch entry, all its columns) is written in place, in f64
    /// and rounded to `T` (the library's Hermite form, its weights formed per parameter).
    fn eval_shared<T: Float>(&self, t: &[f64], extrapolate: Extrapolate, nu: u32, out: &mut [T]) {
        use hermite::basis::{bases, bases_d1, bases_d2};
        use hermite::segment_of;
        use rayon::prelude::*;
        let x = self.curves.knots(0);
        let closed = self.curves.is_closed(0);
        // Per parameter: its segment and the weights of the segment's end points and
        // slopes (dy/dx): the bases, the slopes' scaled by h, all over h^nu (None: NaN).
        let placed: Vec<(usize, Option<[f64; 4]>)> = t
            .iter()
            .map(|&t| match extrapolate.place(x, closed, t) {
                None => (0, None),
                Some(t) => {
                    let k = segment_of(x, t);
                    let h = x[k + 1] - x[k];
                    let u = (t - x[k]) / h;
                    let (w, scale) = match nu {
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
            })
            .collect();
        let (d, groups, m) = (self.dim, self.groups, t.len());
        let k_all = d * groups;
        let curves = &self.curves;
        if out.is_empty() {
            return;
        }
        let n = self.nodes;
        if groups == 1 {
            // One task per batch entry (its m rows); its nodes are the library's own.
            out.par_chunks_mut(m * k_all)
                .enumerate()
                .for_each(|(b, rows)| {
                    let (p, slopes) = (curves.points(b), curves.slopes(b));
                    for (values, &placed) in rows.chunks_exact_mut(k_all).zip(&placed) {
                        row(p, slopes, k_all, values, placed);
                    }
                });
        } else {
            let (p, slopes) = self.node_major.get_or_init(|| {
                let gather = |slopes: bool| {
                    let mut out = vec![0.0; self.batch * n * k_all];
                    out.par_chunks_mut(k_all)
                        .enumerate()
                        .for_each(|(r, values)| {
                            let (b, i) = (r / n, r % n);
                            for (g, v) in values.chunks_exact_mut(d).enumerate() {
                                let s = b * groups + g;
                                let of = if slopes {
                                    curves.slopes(s)
                                } else {
                                    curves.points(s)
                                };
                                v.copy_from_slice(&of[i * d..][..d]);
                            }
                        });
                    out
                };
                (gather(false), gather(true))
            });
            // One task per output row, reading two node rows front to back.
            out.par_chunks_mut(k_all)
                .enumerate()
                .with_min_len(4)
                .for_each(|(r, values)| {
                    let b = r / m;
                    let nodes = b * n * k_all..(b + 1) * n * k_all;
                    row(
                        &p[nodes.clone()],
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
fn spline(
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
    let (x, y) = (x.as_slice()?, y.as_slice()?);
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
    py.detach(|| {
        let mut batch = Batch::new(d)?;
        // Batch entry b's rows of `source` regrouped spline by spline: group g's `rows`
        // points at `[g * rows * d..][..rows * d]`, read front to back.
        let regroup = |source: &[f64], b: usize, rows: usize, into: &mut Vec<f64>| {
            into.resize(groups * rows * d, 0.0);
            for i in 0..rows {
                let row = &source[(b * n + i) * k..][..k];
                for (g, values) in row.chunks_exact(d).enumerate() {
                    into[(g * rows + i) * d..][..d].copy_from_slice(values);
                }
            }
        };
        let (mut grouped, mut grouped_tangents) = (Vec::new(), Vec::new());
        for b in 0..b_count {
            let row = if x_rows == 1 { 0 } else { b };
            let knots = Knots::Explicit(x[row * n..][..n].to_vec());
            if groups > 1 {
                regroup(y, b, points_per, &mut grouped);
            }
            if let Some(t) = tangents {
                regroup(t, b, n, &mut grouped_tangents);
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
                batch.push(points, end, &knots).map_err(|e| match e {
                    // Name the batch entry, not the internal spline of its columns.
                    Error::Spline { problem, .. } => Error::spline(b, problem),
                    other => other,
                })?;
            }
        }
        Ok::<_, Error>(hermite::solve(batch))
    })
    .map_err(py_err)
    .map(|curves| Spline {
        curves,
        batch: b_count,
        groups,
        dim: d,
        nodes: n,
        shared_knots: x_rows == 1,
        node_major: OnceLock::new(),
    })
}

/// A ragged batch as the command reads it, solved (see `hermite.Curves`).
#[pyclass(frozen, module = "hermite._hermite")]
struct Ragged {
    curves: Curves,
}

/// Builds and solves the command's batch: `points` (P, D), `offsets` each spline's first
/// point (the total appended), `ends` one `--end` text for all or one per spline, `knots`
/// a name or per-point values (P,), `tangents` (P, D) explicit slopes.
#[pyfunction]
#[pyo3(signature = (points, offsets, ends, knots, knot_values=None, tangents=None))]
fn curves(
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

    /// Evaluates the batch: `how` is `samples` (per segment, `value` of them), `tolerance`
    /// (`value` in the points' units) or `at` (`params` with `param_offsets`, the total
    /// appended); `derivatives` 0, 1 or 2; `precision` `f32` or `f64`. Returns a dict of
    /// NumPy arrays: points, offsets, t (None per segment), derivatives, second_derivatives.
    #[pyo3(signature = (how, value, params, param_offsets, extrapolate, derivatives, backend, precision))]
    #[allow(clippy::too_many_arguments)]
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        how: &str,
        value: f64,
        params: Option<PyReadonlyArray1<'py, f64>>,
        param_offsets: Option<PyReadonlyArray1<'py, u64>>,
        extrapolate: &str,
        derivatives: u32,
        backend: &str,
        precision: &str,
    ) -> PyResult<Bound<'py, PyDict>> {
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
        let f64_out = match precision {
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

/// Every adapter wgpu finds (`WGPU_BACKEND` and `WGPU_ADAPTER_NAME` narrow the search, as
/// for the command), each a dict: name, backend, device_type, driver, driver_info, vendor,
/// device, and whether hermite could open it (`error` says why not).
#[pyfunction]
fn adapters(py: Python<'_>) -> PyResult<Bound<'_, PyList>> {
    let options = GpuOptions::from_env().map_err(py_err)?;
    let found = py.detach(|| {
        Gpu::open_each(&options)
            .into_iter()
            .map(|(info, gpu)| (info, gpu.err().map(|e| e.to_string())))
            .collect::<Vec<_>>()
    });
    let list = PyList::empty(py);
    for (index, (info, error)) in found.into_iter().enumerate() {
        let d = PyDict::new(py);
        d.set_item("index", index)?;
        d.set_item("name", &info.name)?;
        d.set_item("backend", info.backend.to_str())?;
        d.set_item(
            "device_type",
            format!("{:?}", info.device_type).to_lowercase(),
        )?;
        d.set_item("driver", &info.driver)?;
        d.set_item("driver_info", &info.driver_info)?;
        d.set_item("vendor", info.vendor)?;
        d.set_item("device", info.device)?;
        d.set_item("opened", error.is_none())?;
        d.set_item("error", error)?;
        list.append(d)?;
    }
    Ok(list)
}

/// The Rust half of `hermite`.
#[pymodule]
fn _hermite(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Spline>()?;
    m.add_class::<Ragged>()?;
    m.add_function(wrap_pyfunction!(spline, m)?)?;
    m.add_function(wrap_pyfunction!(curves, m)?)?;
    m.add_function(wrap_pyfunction!(adapters, m)?)?;
    m.add("F32_TOLERANCE", hermite::check::F32_TOLERANCE)?;
    Ok(())
}

/// Makes `arrays` fresh `(len, dim)` NumPy arrays of `T` (points, then the derivatives),
/// lets `fill` write them once with the GIL released, and sets each in `dict` under its name.
fn fill_arrays<T: numpy::Element + Send>(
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
