//! Many one-coordinate splines on the same knots, their points in rows (SciPy's `y` of
//! shape `(n, k)`): one factorisation for all of them, each substitution step a row of `k`
//! values read and written front to back, with no regrouping into splines.

use crate::batch::{End, Row, finite};
use crate::error::{Error, Problem, Result};
use crate::knots::Knots;

/// The slopes of `width` splines of one coordinate each on the same `knots`, their points
/// node-major (`points[i * width + c]` is spline `c`'s point at knot `i`), into `slopes`,
/// laid out alike. For the end conditions that solve one tridiagonal system — natural,
/// clamped, not-a-knot and per-end pairs, a side's values holding `width` numbers, one per
/// spline — with the same rows as [`crate::solve()`]; `Ok(false)`, with nothing written, for
/// the others. Refuses as [`crate::Batch::push`] does, naming spline 0: knots not finite,
/// not increasing or too close, and points or side values not finite or beyond the f32
/// range (the row is the point's index).
pub fn solve_columns(
    end: &End,
    knots: &[f64],
    points: &[f64],
    width: usize,
    slopes: &mut [f64],
) -> Result<bool> {
    let Some((start, finish)) = end.rows() else {
        return Ok(false);
    };
    let n = knots.len();
    let refuse = |problem| Error::spline(0, problem);
    if width == 0 || points.len() != n * width || slopes.len() != n * width {
        return Err(Error::Invalid(format!(
            "{} points and {} slopes for {n} knots of {width} splines",
            points.len(),
            slopes.len()
        )));
    }
    if n < end.min_points() {
        return Err(refuse(Problem::TooFewPoints {
            found: n,
            min: end.min_points(),
            end: end.name(),
        }));
    }
    finite("point", points, width).map_err(refuse)?;
    for (row, what) in [(start, "at the start"), (finish, "at the end")] {
        if let Row::First(v) | Row::Second(v) = row {
            if v.len() != width {
                return Err(refuse(Problem::Conflict(format!(
                    "the derivative {what} has {} values, expected {width}",
                    v.len()
                ))));
            }
            finite("derivative", v, width).map_err(refuse)?;
        }
    }
    Knots::Explicit(knots.to_vec())
        .values(knots, 1, false, &mut Vec::new())
        .map_err(refuse)?;
    let h = |i: usize| knots[i + 1] - knots[i];
    let p = |i: usize| &points[i * width..][..width];
    let delta = |i: usize, c: usize| (p(i + 1)[c] - p(i)[c]) / h(i);
    let last = n - 1;
    // The matrix, as `open` in solve.rs forms it.
    let (mut lower, mut diag, mut upper) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    for i in 1..last {
        (lower[i], diag[i], upper[i]) = (h(i), 2.0 * (h(i - 1) + h(i)), h(i - 1));
    }
    let parabola = n == 3 && matches!((start, finish), (Row::NotAKnot, Row::NotAKnot));
    let (h0, hl) = (h(0), h(n - 2));
    (diag[0], upper[0]) = match start {
        _ if parabola => (1.0, 1.0),
        Row::Natural | Row::Second(_) => (2.0, 1.0),
        Row::First(_) => (1.0, 0.0),
        Row::NotAKnot if n == 2 => (1.0, 0.0),
        Row::NotAKnot => (h(1), h0 + h(1)),
    };
    (lower[last], diag[last]) = match finish {
        _ if parabola => (1.0, 1.0),
        Row::Natural | Row::Second(_) => (1.0, 2.0),
        Row::First(_) => (0.0, 1.0),
        Row::NotAKnot if n == 2 => (0.0, 1.0),
        Row::NotAKnot => (h(n - 3) + hl, h(n - 3)),
    };
    // The end rows' right-hand sides.
    for c in 0..width {
        slopes[c] = match start {
            _ if parabola => 2.0 * delta(0, c),
            Row::Natural => 3.0 * delta(0, c),
            Row::Second(v) => 3.0 * delta(0, c) - 0.5 * v[c] * h0,
            Row::First(v) => v[c],
            Row::NotAKnot if n == 2 => delta(0, c),
            Row::NotAKnot => {
                let (h1, d) = (h(1), h0 + h(1));
                ((h0 + 2.0 * d) * h1 * delta(0, c) + h0 * h0 * delta(1, c)) / d
            }
        };
        slopes[last * width + c] = match finish {
            _ if parabola => 2.0 * delta(1, c),
            Row::Natural => 3.0 * delta(n - 2, c),
            Row::Second(v) => 3.0 * delta(n - 2, c) + 0.5 * v[c] * hl,
            Row::First(v) => v[c],
            Row::NotAKnot if n == 2 => delta(0, c),
            Row::NotAKnot => {
                let (ha, e) = (h(n - 3), h(n - 3) + hl);
                (hl * hl * delta(n - 3, c) + (2.0 * e + hl) * ha * delta(n - 2, c)) / e
            }
        };
    }
    // Thomas, no pivoting (as `Scratch::factor`), a row of `width` right-hand sides a step:
    // the forward elimination forms each interior row's right-hand sides as it goes.
    let mut ratio = vec![0.0; n];
    let mut prev = 0.0;
    for i in 0..n {
        let w = 1.0 / (diag[i] - lower[i] * prev);
        let e = lower[i] * w;
        prev = upper[i] * w;
        ratio[i] = prev;
        let (done, rest) = slopes.split_at_mut(i * width);
        let row = &mut rest[..width];
        if i == 0 {
            row.iter_mut().for_each(|m| *m *= w);
            continue;
        }
        let above = &done[(i - 1) * width..];
        if i == last {
            for (m, a) in row.iter_mut().zip(above) {
                *m = *m * w - e * a;
            }
            continue;
        }
        // 3 (h_i δ_{i-1} + h_{i-1} δ_i), as `interior_rhs` in solve.rs.
        let (hp, hi) = (h(i - 1), h(i));
        let (inv_hp, inv_hi) = (1.0 / hp, 1.0 / hi);
        let (a, b, c) = (p(i - 1), p(i), p(i + 1));
        for ((((m, up), pa), pb), pc) in row.iter_mut().zip(above).zip(a).zip(b).zip(c) {
            let rhs = 3.0 * (hi * ((pb - pa) * inv_hp) + hp * ((pc - pb) * inv_hi));
            *m = rhs * w - e * up;
        }
    }
    for i in (0..last).rev() {
        let (row, below) = slopes[i * width..].split_at_mut(width);
        for (m, b) in row.iter_mut().zip(&below[..width]) {
            *m -= ratio[i] * b;
        }
    }
    Ok(true)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::batch::{Batch, Side};

    /// Each column gets the slopes the library's own solve gives it as a spline alone.
    #[test]
    fn columns_match_single_solves() {
        let mut rng = crate::testing::random::Rng::new(9);
        let width = 5;
        for n in [2, 3, 4, 9] {
            let knots: Vec<f64> = (0..n)
                .scan(0.0, |x, _| {
                    *x += rng.uniform(0.2, 2.0);
                    Some(*x)
                })
                .collect();
            let points: Vec<f64> = (0..n * width).map(|_| rng.uniform(-3.0, 3.0)).collect();
            let values: Vec<f64> = (0..width).map(|_| rng.uniform(-1.0, 1.0)).collect();
            let ends = [
                End::Natural,
                End::NotAKnot,
                End::Pair {
                    start: Side::First(values.clone()),
                    end: Side::Second(values.clone()),
                },
                End::Pair {
                    start: Side::NotAKnot,
                    end: Side::Natural,
                },
            ];
            for end in ends {
                let mut slopes = vec![0.0; n * width];
                assert!(solve_columns(&end, &knots, &points, width, &mut slopes).unwrap());
                for c in 0..width {
                    let column: Vec<f64> = (0..n).map(|i| points[i * width + c]).collect();
                    let one_end = match &end {
                        End::Pair { start, end } => {
                            let pick = |s: &Side| match s {
                                Side::First(v) => Side::First(vec![v[c]]),
                                Side::Second(v) => Side::Second(vec![v[c]]),
                                other => other.clone(),
                            };
                            End::Pair {
                                start: pick(start),
                                end: pick(end),
                            }
                        }
                        other => other.clone(),
                    };
                    let mut batch = Batch::new(1).unwrap();
                    batch
                        .push(&column, one_end, &Knots::Explicit(knots.clone()))
                        .unwrap();
                    let want = crate::solve(batch);
                    for (i, w) in want.slopes(0).iter().enumerate() {
                        let got = slopes[i * width + c];
                        assert!(
                            (got - w).abs() <= 1e-12 * (1.0 + w.abs()),
                            "n {n}, {end:?}, column {c}, node {i}: {got} vs {w}"
                        );
                    }
                }
            }
        }
    }

    /// Bad points and knots are refused with the library's problems.
    #[test]
    fn refuses_bad_input() {
        let mut slopes = vec![0.0; 6];
        let e = solve_columns(&End::Natural, &[0.0, 1.0, 1.0], &[0.0; 6], 2, &mut slopes);
        assert!(e.unwrap_err().to_string().contains("knot"));
        let mut points = [0.0; 6];
        points[3] = f64::NAN;
        let e = solve_columns(&End::Natural, &[0.0, 1.0, 2.0], &points, 2, &mut slopes);
        assert!(e.unwrap_err().to_string().contains("point 1 is not finite"));
        let r = solve_columns(&End::Pchip, &[0.0, 1.0, 2.0], &[0.0; 6], 2, &mut slopes);
        assert!(!r.unwrap());
    }
}
