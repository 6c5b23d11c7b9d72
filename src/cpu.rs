//! Sampling on the CPU: the f64 reference that everything is checked against, and the
//! fast f32 path — the CPU twin of `shaders/eval.wgsl`, reading the same basis table.

use rayon::prelude::*;

use crate::basis::{bases, bases_d1, combine, table};
use crate::curves::Curves;
use crate::error::Result;
use crate::samples::{ChunkOut, Samples, ensure_fits, sample_offsets};
use crate::solve::split_runs;

/// Samples every spline of `curves` with the fast f32 path.
pub fn evaluate(curves: &Curves, samples_per_segment: u32, derivatives: bool) -> Result<Samples> {
    curves.check_f32()?;
    let mut out = Samples::zeroed(curves, samples_per_segment, derivatives)?;
    evaluate_into(
        curves,
        samples_per_segment,
        0,
        &out.offsets,
        &mut out.points,
        out.derivatives.as_deref_mut(),
    );
    Ok(out)
}

/// The fast f32 path into memory the caller owns: splines `first..first + offsets.len() - 1`,
/// laid out by `offsets` (a window of [`sample_offsets`]; `points` holds exactly those
/// samples), so that a large batch can be evaluated in bounded pieces. The caller checks
/// [`Curves::check_f32`] first ([`evaluate`] and [`evaluate_chunks`] do). For each segment, per coordinate:
/// `p = H0 p0 + H1 d0 + H2 d1 + H3 p1` with `d0 = h m_k`, `d1 = h m_{k+1}` rounded to
/// f32 exactly as the GPU's packing does, and the bases from [`table`].
pub fn evaluate_into(
    curves: &Curves,
    samples_per_segment: u32,
    first: usize,
    offsets: &[usize],
    points: &mut [f32],
    derivatives: Option<&mut [f32]>,
) {
    let table = table(samples_per_segment);
    let per = samples_per_segment as usize;
    crate::with_dim!(curves.dim(), D => drive::<D, f32>(
        curves,
        first,
        per,
        offsets,
        points,
        derivatives,
        |c, o, d| fast(&table, c, o, d),
    ))
}

/// The fast f32 path in pieces of whole splines of about `chunk_samples` samples (at least
/// one spline), each handed to `sink` in order: memory stays bounded by the piece size.
pub fn evaluate_chunks(
    curves: &Curves,
    samples_per_segment: u32,
    derivatives: bool,
    chunk_samples: usize,
    mut sink: impl FnMut(ChunkOut<'_>) -> Result<()>,
) -> Result<()> {
    curves.check_f32()?;
    let offsets = sample_offsets(curves, samples_per_segment)?;
    let dim = curves.dim();
    let (mut points, mut derivs) = (Vec::new(), Vec::new());
    let mut first = 0;
    while first < curves.len() {
        let end = offsets[first + 1..]
            .partition_point(|&o| o - offsets[first] <= chunk_samples)
            .max(1)
            + first;
        let len = (offsets[end] - offsets[first]) * dim;
        ensure_fits(
            "a chunk of samples",
            len as u128 * 4 * (1 + u128::from(derivatives)),
        )?;
        points.resize(len, 0.0);
        derivs.resize(if derivatives { len } else { 0 }, 0.0);
        let d = derivatives.then_some(&mut derivs[..]);
        evaluate_into(
            curves,
            samples_per_segment,
            first,
            &offsets[first..=end],
            &mut points,
            d,
        );
        sink(ChunkOut {
            samples: offsets[first]..offsets[end],
            points: &points,
            derivatives: derivatives.then_some(&derivs[..]),
        })?;
        first = end;
    }
    Ok(())
}

/// The f64 reference samples: (offsets per spline, positions, derivatives), laid out as
/// [`Samples`].
pub type Reference = (Vec<usize>, Vec<f64>, Option<Vec<f64>>);

/// The f64 reference: positions (and derivatives), `dim` per sample, laid out as
/// [`Samples`], each computed from the bases at `u = j / S` in f64.
pub fn reference(
    curves: &Curves,
    samples_per_segment: u32,
    derivatives: bool,
) -> Result<Reference> {
    let offsets = sample_offsets(curves, samples_per_segment)?;
    let floats = offsets[curves.len()] * curves.dim();
    ensure_fits(
        "the f64 reference",
        floats as u128 * 8 * (1 + u128::from(derivatives)),
    )?;
    let mut points = vec![0.0; floats];
    let mut derivs = derivatives.then(|| vec![0.0; floats]);
    let per = samples_per_segment as usize;
    let d = derivs.as_deref_mut();
    crate::with_dim!(curves.dim(), D => drive::<D, f64>(curves, 0, per, &offsets, &mut points, d, |c, o, d| {
        exact(per, c, o, d)
    }));

    Ok((offsets, points, derivs))
}

/// One segment's control data in f64: end points, end slopes, and knot spacing `h`.
#[derive(Clone, Copy)]
struct Control<const D: usize> {
    p0: [f64; D],
    m0: [f64; D],
    m1: [f64; D],
    p1: [f64; D],
    h: f64,
}

/// Runs `segment` over every segment of every spline in parallel, handing it the
/// segment's samples (`S`, or `S + 1` for a spline's last segment).
fn drive<const D: usize, T>(
    curves: &Curves,
    first: usize,
    per: usize,
    offsets: &[usize],
    points: &mut [T],
    derivatives: Option<&mut [T]>,
    segment: impl Fn(&Control<D>, &mut [[T; D]], Option<&mut [[T; D]]>) + Sync,
) where
    [T; D]: bytemuck::Pod,
    T: bytemuck::Pod + Send,
{
    let tasks = split_runs(points, offsets, D);
    let dtasks = match derivatives {
        Some(d) => split_runs(d, offsets, D)
            .into_iter()
            .map(|(_, d)| Some(d))
            .collect(),
        None => (0..tasks.len()).map(|_| None).collect::<Vec<_>>(),
    };
    tasks
        .into_par_iter()
        .zip(dtasks)
        .for_each(|((splines, out), dout)| {
            let out: &mut [[T; D]] = bytemuck::cast_slice_mut(out);
            let mut dout: Option<&mut [[T; D]]> = dout.map(bytemuck::cast_slice_mut);
            let mut at = 0;
            for s in splines.start + first..splines.end + first {
                let (x, p, m) = (curves.knots(s), curves.points(s), curves.slopes(s));
                let segments = x.len() - 1;
                for k in 0..segments {
                    let h = x[k + 1] - x[k];
                    let c = Control::<D> {
                        p0: std::array::from_fn(|i| p[k * D + i]),
                        m0: std::array::from_fn(|i| m[k * D + i]),
                        m1: std::array::from_fn(|i| m[(k + 1) * D + i]),
                        p1: std::array::from_fn(|i| p[(k + 1) * D + i]),
                        h,
                    };
                    let n = per + usize::from(k + 1 == segments);
                    let d = dout.as_deref_mut().map(|d| &mut d[at..at + n]);
                    segment(&c, &mut out[at..at + n], d);
                    at += n;
                }
            }
        });
}

/// f64 reference for one segment: the bases at `u = j / S`, `j = 0..out.len()`.
fn exact<const D: usize>(
    per: usize,
    c: &Control<D>,
    out: &mut [[f64; D]],
    derivs: Option<&mut [[f64; D]]>,
) {
    let d0: [f64; D] = std::array::from_fn(|i| c.h * c.m0[i]);
    let d1: [f64; D] = std::array::from_fn(|i| c.h * c.m1[i]);
    for (j, o) in out.iter_mut().enumerate() {
        let w = bases(j as f64 / per as f64);
        *o = std::array::from_fn(|i| combine(w, c.p0[i], d0[i], d1[i], c.p1[i]));
    }
    if let Some(derivs) = derivs {
        for (j, o) in derivs.iter_mut().enumerate() {
            let w = bases_d1(j as f64 / per as f64);
            *o = std::array::from_fn(|i| combine(w, c.p0[i], d0[i], d1[i], c.p1[i]) / c.h);
        }
    }
}

/// Fast f32 path for one segment, the twin of `eval` in `shaders/eval.wgsl`: control
/// data rounded to f32, `d = h m` and `1 / h` formed in f32, bases from the table.
fn fast<const D: usize>(
    table: &[[f32; 8]],
    c: &Control<D>,
    out: &mut [[f32; D]],
    derivs: Option<&mut [[f32; D]]>,
) {
    let h = c.h as f32;
    let p0 = c.p0.map(|v| v as f32);
    let p1 = c.p1.map(|v| v as f32);
    let dp: [f32; D] = std::array::from_fn(|i| p1[i] - p0[i]);
    let d0 = c.m0.map(|v| v as f32 * h);
    let d1 = c.m1.map(|v| v as f32 * h);
    // p0 + H3 (p1 - p0) + H1 d0 + H2 d1, as `hermite` in the shader (H0 = 1 - H3).
    for (o, w) in out.iter_mut().zip(table) {
        for i in 0..D {
            o[i] = p0[i] + w[3] * dp[i] + w[1] * d0[i] + w[2] * d1[i];
        }
    }
    if let Some(derivs) = derivs {
        let inv_h = 1.0 / h;
        for (o, w) in derivs.iter_mut().zip(table) {
            for i in 0..D {
                o[i] = (w[7] * dp[i] + w[5] * d0[i] + w[6] * d1[i]) * inv_h;
            }
        }
    }
}
