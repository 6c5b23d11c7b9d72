//! Sampling on the CPU: the f64 reference that everything is checked against, and the
//! fast f32 path — the CPU twin of `shaders/eval.wgsl`, reading the same basis table.

use rayon::prelude::*;
use wide::f32x4;

use crate::basis::{bases, bases_d1, combine, table};
use crate::curves::Curves;
use crate::error::{Error, Result};
use crate::samples::{ChunkOut, Samples, Sink, ensure_fits};
use crate::sampling::{Derivatives, Layout, Sampling};
use crate::solve::split_runs;

/// Samples in one piece of [`stream`]: about 16 MB of 2-D positions.
pub const CHUNK_SAMPLES: usize = 1 << 22;

/// Samples every spline of `curves` with the fast f32 path.
pub fn evaluate(curves: &Curves, sampling: &Sampling, derivatives: Derivatives) -> Result<Samples> {
    curves.check_f32()?;
    let mut out = Samples::zeroed(Layout::new(curves, sampling, derivatives)?)?;
    let Samples {
        layout,
        points,
        derivatives,
    } = &mut out;
    evaluate_into(curves, layout, points, derivatives.as_deref_mut())?;
    Ok(out)
}

/// The fast f32 path into memory the caller owns, laid out by `layout` (made for these
/// `curves`): `points` (and `derivatives`, when the layout has them) hold exactly
/// `layout.floats()` values. For each segment, per coordinate:
/// `p = p0 + H3 (p1 - p0) + H1 d0 + H2 d1` with `d0 = h m_k`, `d1 = h m_{k+1}` rounded to
/// f32 exactly as the GPU's packing does, and the bases from [`table`].
pub fn evaluate_into(
    curves: &Curves,
    layout: &Layout,
    points: &mut [f32],
    derivatives: Option<&mut [f32]>,
) -> Result<()> {
    curves.check_f32()?;
    layout.check_matches(curves)?;
    let floats = layout.floats();
    let given = derivatives.as_ref().map(|d| d.len());
    if points.len() != floats || given != layout.derivatives.first().then_some(floats) {
        return Err(Error::Invalid(format!(
            "evaluate_into: the output holds {} floats (derivatives {given:?}), the layout {floats}",
            points.len()
        )));
    }
    let Sampling::PerSegment(per) = layout.sampling;
    evaluate_window(curves, per, 0, &layout.offsets, points, derivatives);
    Ok(())
}

/// The fast f32 path over splines `first..first + offsets.len() - 1`, laid out by
/// `offsets` (a window of the layout's; `points` holds exactly those samples).
fn evaluate_window(
    curves: &Curves,
    samples_per_segment: u32,
    first: usize,
    offsets: &[usize],
    points: &mut [f32],
    derivatives: Option<&mut [f32]>,
) {
    let table = table(samples_per_segment);
    let per = samples_per_segment as usize;
    crate::with_dim!(curves.dim(), D => {
        // A block is one SSE register (4 floats) where D divides 4, three for dim 3.
        if D == 3 {
            let blocks = blocked::<D, 3>(&table);
            drive::<D, f32>(curves, first, per, offsets, points, derivatives, |c, o, d| {
                fast::<D, 3>(&table, &blocks, c, o, d)
            })
        } else {
            let blocks = blocked::<D, 1>(&table);
            drive::<D, f32>(curves, first, per, offsets, points, derivatives, |c, o, d| {
                fast::<D, 1>(&table, &blocks, c, o, d)
            })
        }
    })
}

/// One block of `R` registers of output (`4 R / D` samples): for each of H3, H1, H2,
/// H3', H1', H2', its value at each float's sample.
type Block<const R: usize> = [[f32x4; R]; 6];

/// The basis table regrouped in blocks of `4 R / D` samples, each basis repeated for the
/// D coordinates of its sample, so that the fast path runs a register at a time with no
/// shuffles. A last, partial block is left to the table.
fn blocked<const D: usize, const R: usize>(table: &[[f32; 8]]) -> Vec<Block<R>> {
    assert_eq!(4 * R % D, 0, "a block holds whole samples");
    table[..table.len() - 1]
        .chunks_exact(4 * R / D)
        .map(|rows| {
            std::array::from_fn(|q| {
                let column = [3, 1, 2, 7, 5, 6][q];
                std::array::from_fn(|r| {
                    f32x4::new(std::array::from_fn(|l| rows[(4 * r + l) / D][column]))
                })
            })
        })
        .collect()
}

/// The fast f32 path in pieces of whole splines of about [`CHUNK_SAMPLES`] samples (at
/// least one spline), each handed to `sink` in order: memory stays bounded by the piece.
pub fn stream(
    curves: &Curves,
    sampling: &Sampling,
    derivatives: Derivatives,
    sink: &mut (impl Sink + ?Sized),
) -> Result<()> {
    curves.check_f32()?;
    let layout = Layout::new(curves, sampling, derivatives)?;
    sink.begin(&layout)?;
    let Sampling::PerSegment(per) = *sampling;
    let (offsets, dim, derivatives) = (&layout.offsets, layout.dim, derivatives.first());
    let (mut points, mut derivs) = (Vec::new(), Vec::new());
    let mut first = 0;
    while first < curves.len() {
        let end = offsets[first + 1..]
            .partition_point(|&o| o - offsets[first] <= CHUNK_SAMPLES)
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
        evaluate_window(curves, per, first, &offsets[first..=end], &mut points, d);
        sink.chunk(&ChunkOut {
            samples: offsets[first]..offsets[end],
            points: &points,
            derivatives: derivatives.then_some(&derivs[..]),
        })?;
        first = end;
    }
    Ok(())
}

/// The f64 reference: positions (and derivatives) laid out as the f32 evaluators' output,
/// each computed from the bases at `u = j / S` in f64.
pub fn reference(
    curves: &Curves,
    sampling: &Sampling,
    derivatives: Derivatives,
) -> Result<Samples<f64>> {
    let mut out = Samples::<f64>::zeroed(Layout::new(curves, sampling, derivatives)?)?;
    let Sampling::PerSegment(per) = *sampling;
    let per = per as usize;
    let d = out.derivatives.as_deref_mut();
    crate::with_dim!(curves.dim(), D => drive::<D, f64>(curves, 0, per, &out.layout.offsets, &mut out.points, d, |c, o, d| {
        exact(per, c, o, d)
    }));
    Ok(out)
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
/// data rounded to f32, `d = h m` and `1 / h` formed in f32, bases from the table. Whole
/// blocks run from `blocks` four floats at a time, the rest (the final knot, or S not a
/// multiple of the block) from `table`, with the same arithmetic in the same order.
fn fast<const D: usize, const R: usize>(
    table: &[[f32; 8]],
    blocks: &[Block<R>],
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
    let inv_h = 1.0 / h;
    // The control data along a block: coordinate f % D at float f.
    let spread = |v: [f32; D]| -> [f32x4; R] {
        std::array::from_fn(|r| f32x4::new(std::array::from_fn(|l| v[(4 * r + l) % D])))
    };
    let (p0s, dps, d0s, d1s) = (spread(p0), spread(dp), spread(d0), spread(d1));
    let whole = blocks.len().min(out.len() * D / (4 * R));
    // p0 + H3 (p1 - p0) + H1 d0 + H2 d1, as `hermite` in the shader (H0 = 1 - H3).
    let (head, rest) = split_blocks::<D, R>(out, whole);
    for (o, w) in head.iter_mut().zip(blocks) {
        for r in 0..R {
            let v = p0s[r] + w[0][r] * dps[r] + w[1][r] * d0s[r] + w[2][r] * d1s[r];
            o[r] = v.to_array();
        }
    }
    for (o, w) in rest.iter_mut().zip(&table[whole * 4 * R / D..]) {
        for i in 0..D {
            o[i] = p0[i] + w[3] * dp[i] + w[1] * d0[i] + w[2] * d1[i];
        }
    }
    if let Some(derivs) = derivs {
        let inv = f32x4::splat(inv_h);
        let (head, rest) = split_blocks::<D, R>(derivs, whole);
        for (o, w) in head.iter_mut().zip(blocks) {
            for r in 0..R {
                let v = (w[3][r] * dps[r] + w[4][r] * d0s[r] + w[5][r] * d1s[r]) * inv;
                o[r] = v.to_array();
            }
        }
        for (o, w) in rest.iter_mut().zip(&table[whole * 4 * R / D..]) {
            for i in 0..D {
                o[i] = (w[7] * dp[i] + w[5] * d0[i] + w[6] * d1[i]) * inv_h;
            }
        }
    }
}

/// A segment's samples as `whole` blocks of R registers, and the samples after them.
fn split_blocks<const D: usize, const R: usize>(
    out: &mut [[f32; D]],
    whole: usize,
) -> (&mut [[[f32; 4]; R]], &mut [[f32; D]]) {
    let (head, rest) = out.split_at_mut(whole * 4 * R / D);
    let floats: &mut [f32] = bytemuck::cast_slice_mut(head);
    (floats.as_chunks_mut::<4>().0.as_chunks_mut::<R>().0, rest)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The blocked loop gives bit for bit what the plain per-sample formula gives, for
    /// every dim and for S that do and do not fill whole blocks (the rest from the table).
    #[test]
    fn blocks_match_the_plain_formula() {
        for dim in 1..=4 {
            let curves = crate::solve(crate::random::mixed(dim, 40, dim as u64));
            for per in 1..=13 {
                let got =
                    evaluate(&curves, &Sampling::PerSegment(per), Derivatives::First).unwrap();
                let table = table(per);
                let (mut points, mut derivs) = (Vec::new(), Vec::new());
                for s in 0..curves.len() {
                    let (x, p, m) = (curves.knots(s), curves.points(s), curves.slopes(s));
                    for k in 0..x.len() - 1 {
                        let h = (x[k + 1] - x[k]) as f32;
                        let last = k + 2 == x.len();
                        for w in &table[..per as usize + usize::from(last)] {
                            for i in 0..dim {
                                let (p0, p1) = (p[k * dim + i] as f32, p[(k + 1) * dim + i] as f32);
                                let d0 = m[k * dim + i] as f32 * h;
                                let d1 = m[(k + 1) * dim + i] as f32 * h;
                                let dp = p1 - p0;
                                points.push(p0 + w[3] * dp + w[1] * d0 + w[2] * d1);
                                derivs.push((w[7] * dp + w[5] * d0 + w[6] * d1) * (1.0 / h));
                            }
                        }
                    }
                }
                let same = |a: &[f32], b: &[f32]| {
                    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
                };
                assert!(
                    same(&got.points, &points),
                    "dim {dim}, S = {per}: positions"
                );
                assert!(
                    same(got.derivatives.as_deref().unwrap(), &derivs),
                    "dim {dim}, S = {per}: derivatives"
                );
            }
        }
    }
}
