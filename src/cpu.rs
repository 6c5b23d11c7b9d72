//! Sampling on the CPU: the f64 reference that everything is checked against, and the
//! fast f32 path — the CPU twin of `shaders/eval.wgsl`, reading the same basis table.

use rayon::prelude::*;
use wide::f32x4;

use crate::basis::{bases, bases_d1, bases_d2, combine, table};
use crate::curves::Curves;
use crate::error::Result;
use crate::memory::ensure_fits;
use crate::samples::{ChunkOut, Samples, Sink};
use crate::sampling::{Derivatives, Layout, Sampling, segment_of};
use crate::solve::split_runs;

/// Samples in one piece of [`stream`]: about 16 MB of 2-D positions.
pub const CHUNK_SAMPLES: usize = 1 << 22;

/// Samples every spline of `curves` with the fast f32 path.
pub fn evaluate(curves: &Curves, sampling: &Sampling, derivatives: Derivatives) -> Result<Samples> {
    curves.check_f32()?;
    if let Some((layout, points)) = placed_points(curves, sampling, derivatives)? {
        return Ok(Samples {
            layout,
            points,
            derivatives: None,
            second_derivatives: None,
        });
    }
    filled(
        Layout::new(curves, sampling, derivatives)?,
        |layout, out| evaluate_window(curves, layout, 0, &layout.offsets, out),
    )
}

/// For positions alone within a tolerance, the layout and the positions the placement
/// formed as it walked (in f64 and rounded, as the fast path forms them at placed
/// parameters), so that nothing is evaluated twice; `None` for any other sampling.
fn placed_points(
    curves: &Curves,
    sampling: &Sampling,
    derivatives: Derivatives,
) -> Result<Option<(Layout, Vec<f32>)>> {
    let (Sampling::Tolerance(t), Derivatives::None) = (sampling, derivatives) else {
        return Ok(None);
    };
    let (placement, points) = crate::tolerance::place_evaluated(curves, *t)?;
    Ok(Some((
        Layout::placed(curves, *t, derivatives, placement),
        points,
    )))
}

/// The fast f32 path into memory the caller owns, laid out by `layout` (made for these
/// `curves`): `points`, and the derivatives the layout has, hold exactly
/// `layout.floats()` values each. For each segment, per coordinate:
/// `p = p0 + H3 (p1 - p0) + H1 d0 + H2 d1` with `d0 = h m_k`, `d1 = h m_{k+1}` rounded to
/// f32 exactly as the GPU's packing does, and the bases from [`table`].
pub fn evaluate_into(
    curves: &Curves,
    layout: &Layout,
    points: &mut [f32],
    derivatives: Option<&mut [f32]>,
    second_derivatives: Option<&mut [f32]>,
) -> Result<()> {
    curves.check_f32()?;
    let out = Out::checked(curves, layout, points, derivatives, second_derivatives)?;
    evaluate_window(curves, layout, 0, &layout.offsets, out);
    Ok(())
}

/// Where a window of samples goes: positions, and the derivatives asked for.
struct Out<'a, T> {
    points: &'a mut [T],
    derivatives: Option<&'a mut [T]>,
    second_derivatives: Option<&'a mut [T]>,
}

impl<'a, T> Out<'a, T> {
    /// The caller's arrays for the samples of `layout`, refused unless the layout is made
    /// for `curves` and each array holds exactly `layout.floats()` values.
    fn checked(
        curves: &Curves,
        layout: &Layout,
        points: &'a mut [T],
        derivatives: Option<&'a mut [T]>,
        second_derivatives: Option<&'a mut [T]>,
    ) -> Result<Self> {
        layout.check_matches(curves)?;
        layout.check_arrays(
            points.len(),
            derivatives.as_deref().map(<[T]>::len),
            second_derivatives.as_deref().map(<[T]>::len),
        )?;
        Ok(Out {
            points,
            derivatives,
            second_derivatives,
        })
    }
}

/// Zeroed samples for `layout` (made for the curves `fill` samples), filled by `fill`:
/// what [`evaluate`] and the reference share.
fn filled<T: Copy + Default>(
    layout: Layout,
    fill: impl FnOnce(&Layout, Out<'_, T>),
) -> Result<Samples<T>> {
    let mut samples = Samples::<T>::zeroed(layout)?;
    let Samples {
        layout,
        points,
        derivatives,
        second_derivatives,
    } = &mut samples;
    let out = Out {
        points,
        derivatives: derivatives.as_deref_mut(),
        second_derivatives: second_derivatives.as_deref_mut(),
    };
    fill(layout, out);
    Ok(samples)
}

/// The fast f32 path over splines `first..first + offsets.len() - 1`, laid out by
/// `offsets` (a window of the layout's; `out` holds exactly those samples). At given or
/// placed parameters each sample is computed in f64 and rounded.
fn evaluate_window(
    curves: &Curves,
    layout: &Layout,
    first: usize,
    offsets: &[usize],
    out: Out<'_, f32>,
) {
    let samples_per_segment = match &layout.sampling {
        Sampling::PerSegment(per) => *per,
        _ => {
            let round = |v: f64| v as f32;
            return crate::with_dim!(curves.dim(), D => at::<D, f32>(curves, layout, first, offsets, out, round));
        }
    };
    let table = table(samples_per_segment);
    let per = samples_per_segment as usize;
    crate::with_dim!(curves.dim(), D => {
        // A block is one SSE register (4 floats) where D divides 4, three for dim 3.
        if D == 3 {
            let blocks = blocked::<D, 3>(&table);
            drive::<D, f32>(curves, first, per, offsets, out, |c, o| {
                fast::<D, 3>(&table, &blocks, c, o)
            })
        } else {
            let blocks = blocked::<D, 1>(&table);
            drive::<D, f32>(curves, first, per, offsets, out, |c, o| {
                fast::<D, 1>(&table, &blocks, c, o)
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
fn blocked<const D: usize, const R: usize>(table: &[[f32; 12]]) -> Vec<Block<R>> {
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

/// The f64 reference of `curves` under `sampling`, handed to `sink` (what `--precision
/// f64` writes). It is computed whole and handed over as one chunk, so it needs memory
/// for all of it (refused beforehand when that is more than the machine has).
pub fn stream_reference(
    curves: &Curves,
    sampling: &Sampling,
    derivatives: Derivatives,
    sink: &mut (impl Sink<f64> + ?Sized),
) -> Result<()> {
    let layout = Layout::new(curves, sampling, derivatives)?;
    sink.begin(&layout)?;
    let len = layout.len();
    let r = reference_in(curves, layout)?;
    sink.chunk(&ChunkOut {
        samples: 0..len,
        points: &r.points,
        derivatives: r.derivatives.as_deref(),
        second_derivatives: r.second_derivatives.as_deref(),
    })
}

/// The fast f32 path in pieces of whole splines of about [`CHUNK_SAMPLES`] samples (at
/// least one spline), each handed to `sink` in order: memory stays bounded by the piece,
/// but for positions alone within a tolerance, which the placement forms as it walks and
/// holds for the whole batch (with each sample's knot parameter, which every placement
/// holds).
pub fn stream(
    curves: &Curves,
    sampling: &Sampling,
    derivatives: Derivatives,
    sink: &mut (impl Sink + ?Sized),
) -> Result<()> {
    curves.check_f32()?;
    let (layout, placed) = match placed_points(curves, sampling, derivatives)? {
        Some((layout, points)) => (layout, Some(points)),
        None => (Layout::new(curves, sampling, derivatives)?, None),
    };
    sink.begin(&layout)?;
    let (offsets, dim) = (&layout.offsets, layout.dim);
    let (first_order, second_order) = (derivatives.first(), derivatives.second());
    let (mut points, mut d1, mut d2) = (Vec::new(), Vec::new(), Vec::new());
    let mut first = 0;
    while first < curves.len() {
        let end = offsets[first + 1..]
            .partition_point(|&o| o - offsets[first] <= CHUNK_SAMPLES)
            .max(1)
            + first;
        if let Some(points) = &placed {
            sink.chunk(&ChunkOut {
                samples: offsets[first]..offsets[end],
                points: &points[offsets[first] * dim..offsets[end] * dim],
                derivatives: None,
                second_derivatives: None,
            })?;
            first = end;
            continue;
        }
        let len = (offsets[end] - offsets[first]) * dim;
        ensure_fits(
            "a chunk of samples",
            len as u128 * 4 * derivatives.arrays() as u128,
        )?;
        points.resize(len, 0.0);
        d1.resize(if first_order { len } else { 0 }, 0.0);
        d2.resize(if second_order { len } else { 0 }, 0.0);
        let out = Out {
            points: &mut points,
            derivatives: first_order.then_some(&mut d1[..]),
            second_derivatives: second_order.then_some(&mut d2[..]),
        };
        evaluate_window(curves, &layout, first, &offsets[first..=end], out);
        sink.chunk(&ChunkOut {
            samples: offsets[first]..offsets[end],
            points: &points,
            derivatives: first_order.then_some(&d1[..]),
            second_derivatives: second_order.then_some(&d2[..]),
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
    reference_in(curves, Layout::new(curves, sampling, derivatives)?)
}

/// The f64 reference laid out by `layout`, a layout already made for `curves` (so that a
/// tolerance placement is not made again).
pub(crate) fn reference_in(curves: &Curves, layout: Layout) -> Result<Samples<f64>> {
    filled(layout, |layout, out| fill_reference(curves, layout, out))
}

/// The f64 reference into memory the caller owns, laid out by `layout` (made for these
/// `curves`): `points`, and the derivatives the layout has, hold exactly
/// `layout.floats()` values each (as for [`evaluate_into`]).
pub fn reference_into(
    curves: &Curves,
    layout: &Layout,
    points: &mut [f64],
    derivatives: Option<&mut [f64]>,
    second_derivatives: Option<&mut [f64]>,
) -> Result<()> {
    let out = Out::checked(curves, layout, points, derivatives, second_derivatives)?;
    fill_reference(curves, layout, out);
    Ok(())
}

/// The f64 reference of every spline of `curves` into `o`, laid out by `layout`.
fn fill_reference(curves: &Curves, layout: &Layout, o: Out<'_, f64>) {
    match &layout.sampling {
        Sampling::PerSegment(per) => {
            let per = *per as usize;
            crate::with_dim!(curves.dim(), D => drive::<D, f64>(curves, 0, per, &layout.offsets, o, |c, o| {
                exact(per, c, o)
            }));
        }
        _ => {
            let offsets = &layout.offsets;
            crate::with_dim!(curves.dim(), D => at::<D, f64>(curves, layout, 0, offsets, o, |v| v));
        }
    }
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

impl<const D: usize> Control<D> {
    /// Segment `k` of a spline with knots `x`, points `p` and slopes `m`.
    fn of(x: &[f64], p: &[f64], m: &[f64], k: usize) -> Self {
        Control {
            p0: std::array::from_fn(|i| p[k * D + i]),
            m0: std::array::from_fn(|i| m[k * D + i]),
            m1: std::array::from_fn(|i| m[(k + 1) * D + i]),
            p1: std::array::from_fn(|i| p[(k + 1) * D + i]),
            h: x[k + 1] - x[k],
        }
    }
}

/// One segment's share of the outputs: its samples (`S`, or `S + 1` for a spline's last
/// segment), `D` values each.
struct SegmentOut<'a, T, const D: usize> {
    points: &'a mut [[T; D]],
    derivatives: Option<&'a mut [[T; D]]>,
    second_derivatives: Option<&'a mut [[T; D]]>,
}

/// Runs `segment` over every segment of every spline in parallel, handing it the
/// segment's share of `out`.
fn drive<const D: usize, T>(
    curves: &Curves,
    first: usize,
    per: usize,
    offsets: &[usize],
    out: Out<'_, T>,
    segment: impl Fn(&Control<D>, SegmentOut<'_, T, D>) + Sync,
) where
    [T; D]: bytemuck::Pod,
    T: bytemuck::Pod + Send,
{
    out.split(offsets, D)
        .into_par_iter()
        .for_each(|(splines, o)| {
            let points: &mut [[T; D]] = bytemuck::cast_slice_mut(o.points);
            let mut d1: Option<&mut [[T; D]]> = o.derivatives.map(bytemuck::cast_slice_mut);
            let mut d2: Option<&mut [[T; D]]> = o.second_derivatives.map(bytemuck::cast_slice_mut);
            let mut at = 0;
            for s in splines.start + first..splines.end + first {
                let (x, p, m) = (curves.knots(s), curves.points(s), curves.slopes(s));
                let segments = x.len() - 1;
                for k in 0..segments {
                    let c = Control::<D>::of(x, p, m, k);
                    let n = per + usize::from(k + 1 == segments);
                    let range = at..at + n;
                    segment(
                        &c,
                        SegmentOut {
                            points: &mut points[range.clone()],
                            derivatives: d1.as_deref_mut().map(|d| &mut d[range.clone()]),
                            second_derivatives: d2.as_deref_mut().map(|d| &mut d[range]),
                        },
                    );
                    at += n;
                }
            }
        });
}

/// Splines `first..` at the parameters of `layout` (given or placed; `offsets` a window of
/// the layout's), in f64, each value converted by `convert`: `u = (t - x_k) / h_k` in the
/// segment `k` the sample was placed in, or, for given parameters, the one `segment_of`
/// finds after [`Extrapolate::place`](crate::sampling::Extrapolate::place), and the Hermite form and its derivatives there;
/// NaN where a given parameter is outside the knots and `Nan` is asked for.
fn at<const D: usize, T>(
    curves: &Curves,
    layout: &Layout,
    first: usize,
    offsets: &[usize],
    out: Out<'_, T>,
    convert: impl Fn(f64) -> T + Sync,
) where
    T: bytemuck::Pod + Send,
{
    let (parameters, extrapolate) = layout
        .given()
        .expect("a layout not per segment has its parameters");
    out.split(offsets, D)
        .into_par_iter()
        .for_each(|(splines, o)| {
            let (points, mut d1, mut d2) = (o.points, o.derivatives, o.second_derivatives);
            let mut at = 0;
            // Sample `at` of the window at `u` (NaN outside the knots where asked for) on
            // segment `c`: only the orders asked for.
            let mut emit = |c: &Control<D>, u: f64| {
                let write = |array: &mut [T], w: [f64; 4], scale: f64| {
                    for i in 0..D {
                        let v = combine(w, c.p0[i], c.h * c.m0[i], c.h * c.m1[i], c.p1[i]);
                        array[at * D + i] = convert(if scale == 1.0 { v } else { v / scale });
                    }
                };
                write(points, bases(u), 1.0);
                if let Some(d1) = d1.as_deref_mut() {
                    write(d1, bases_d1(u), c.h);
                }
                if let Some(d2) = d2.as_deref_mut() {
                    write(d2, bases_d2(u), c.h * c.h);
                }
                at += 1;
            };
            for s in splines.start + first..splines.end + first {
                let (x, p, m) = (curves.knots(s), curves.points(s), curves.slopes(s));
                let ts = parameters.spline(s);
                if let Some(placement) = &layout.placement {
                    // Placed: the segments' first samples say where each sample lies, so
                    // no search.
                    let g = curves.node_offsets()[s] - s;
                    let starts = &placement.segments[g..=g + curves.segments(s)];
                    for (k, run) in starts.windows(2).enumerate() {
                        let c = Control::<D>::of(x, p, m, k);
                        let run = run[0] - layout.offsets[s]..run[1] - layout.offsets[s];
                        for &t in &ts[run] {
                            emit(&c, (t - x[k]) / c.h);
                        }
                    }
                    continue;
                }
                for &t in ts {
                    let placed = extrapolate.place(x, curves.is_closed(s), t);
                    let (k, u) = placed.map_or((0, f64::NAN), |t| {
                        let k = segment_of(x, t);
                        (k, (t - x[k]) / (x[k + 1] - x[k]))
                    });
                    emit(&Control::of(x, p, m, k), u);
                }
            }
        });
}

impl<'a, T: Send> Out<'a, T> {
    /// The outputs cut as [`split_runs`] cuts a batch into parallel tasks: runs of whole
    /// splines (`dim` values a sample at `offsets`), each with its share of every array.
    fn split(self, offsets: &[usize], dim: usize) -> Vec<(std::ops::Range<usize>, Out<'a, T>)> {
        let tasks = split_runs(self.points, offsets, dim);
        let shares = |out: Option<&'a mut [T]>| -> Vec<Option<&'a mut [T]>> {
            match out {
                Some(d) => split_runs(d, offsets, dim)
                    .into_iter()
                    .map(|(_, d)| Some(d))
                    .collect(),
                None => (0..tasks.len()).map(|_| None).collect(),
            }
        };
        let d1 = shares(self.derivatives);
        let d2 = shares(self.second_derivatives);
        tasks
            .into_iter()
            .zip(d1.into_iter().zip(d2))
            .map(|((splines, points), (derivatives, second_derivatives))| {
                let out = Out {
                    points,
                    derivatives,
                    second_derivatives,
                };
                (splines, out)
            })
            .collect()
    }
}

/// f64 reference for one segment: the bases at `u = j / S`, `j = 0..out.len()`.
fn exact<const D: usize>(per: usize, c: &Control<D>, out: SegmentOut<'_, f64, D>) {
    let d0: [f64; D] = std::array::from_fn(|i| c.h * c.m0[i]);
    let d1: [f64; D] = std::array::from_fn(|i| c.h * c.m1[i]);
    let at = |o: &mut [[f64; D]], bases: fn(f64) -> [f64; 4], scale: f64| {
        for (j, o) in o.iter_mut().enumerate() {
            let w = bases(j as f64 / per as f64);
            *o = std::array::from_fn(|i| combine(w, c.p0[i], d0[i], d1[i], c.p1[i]) / scale);
        }
    };
    at(out.points, bases, 1.0);
    if let Some(o) = out.derivatives {
        at(o, bases_d1, c.h);
    }
    if let Some(o) = out.second_derivatives {
        at(o, bases_d2, c.h * c.h);
    }
}

/// Fast f32 path for one segment, the twin of `eval` in `shaders/eval.wgsl`: control
/// data rounded to f32, `d = h m` and `1 / h` formed in f32, bases from the table. Whole
/// blocks run from `blocks` four floats at a time, the rest (the final knot, or S not a
/// multiple of the block) from `table`, with the same arithmetic in the same order. Second
/// derivatives, `(H3'' (p1 - p0) + H1'' d0 + H2'' d1) / h / h`, run a sample at a time.
fn fast<const D: usize, const R: usize>(
    table: &[[f32; 12]],
    blocks: &[Block<R>],
    c: &Control<D>,
    out: SegmentOut<'_, f32, D>,
) {
    let h = c.h as f32;
    let p0 = c.p0.map(|v| v as f32);
    // p1 - p0 formed in f64 and then rounded, as the GPU's packing does (close points far
    // from zero keep their difference).
    let dp: [f32; D] = std::array::from_fn(|i| (c.p1[i] - c.p0[i]) as f32);
    let d0 = c.m0.map(|v| v as f32 * h);
    let d1 = c.m1.map(|v| v as f32 * h);
    let inv_h = 1.0 / h;
    // The control data along a block: coordinate f % D at float f.
    let spread = |v: [f32; D]| -> [f32x4; R] {
        std::array::from_fn(|r| f32x4::new(std::array::from_fn(|l| v[(4 * r + l) % D])))
    };
    let (p0s, dps, d0s, d1s) = (spread(p0), spread(dp), spread(d0), spread(d1));
    let whole = blocks.len().min(out.points.len() * D / (4 * R));
    // p0 + H3 (p1 - p0) + H1 d0 + H2 d1, as `hermite` in the shader (H0 = 1 - H3).
    let (head, rest) = split_blocks::<D, R>(out.points, whole);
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
    if let Some(derivs) = out.derivatives {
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
    if let Some(second) = out.second_derivatives {
        for (o, w) in second.iter_mut().zip(table) {
            for i in 0..D {
                o[i] = (w[11] * dp[i] + w[9] * d0[i] + w[10] * d1[i]) * inv_h * inv_h;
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
            let curves = crate::solve(crate::testing::random::mixed(dim, 40, dim as u64));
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
                                let p0 = p[k * dim + i] as f32;
                                let d0 = m[k * dim + i] as f32 * h;
                                let d1 = m[(k + 1) * dim + i] as f32 * h;
                                let dp = (p[(k + 1) * dim + i] - p[k * dim + i]) as f32;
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
