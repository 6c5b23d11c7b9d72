//! Properties of the slope rules beyond the tridiagonal solve's own: each condition of a
//! `[START, END]` pair holds at its end, `pchip` never overshoots monotone data, `akima`
//! and `makima` reproduce straight lines, and `makima` does not ring on a step. (Agreement
//! with SciPy is `tests/scipy.rs`; the GPU's, `tests/gpu.rs`.)

use hermite::{Batch, Curves, End, Knots, Side, solve};
use proptest::prelude::*;

const CASES: u32 = 64;

fn knots(n: usize, explicit: Option<Vec<f64>>) -> Knots {
    match explicit {
        Some(gaps) => {
            let mut x = 0.0;
            Knots::Explicit(
                (0..n)
                    .map(|i| {
                        if i > 0 {
                            x += gaps[i - 1];
                        }
                        x
                    })
                    .collect(),
            )
        }
        None => Knots::Uniform,
    }
}

/// The third derivative of segment `k`, coordinate `c`, in x.
fn third(curves: &Curves, k: usize, c: usize) -> f64 {
    let (x, p, m, d) = (
        curves.knots(0),
        curves.points(0),
        curves.slopes(0),
        curves.dim(),
    );
    let h = x[k + 1] - x[k];
    let (p0, p1) = (p[k * d + c], p[(k + 1) * d + c]);
    let (m0, m1) = (m[k * d + c], m[(k + 1) * d + c]);
    (12.0 * (p0 - p1) + 6.0 * h * (m0 + m1)) / (h * h * h)
}

fn side() -> impl Strategy<Value = (u8, Vec<f64>)> {
    (0..4u8, prop::collection::vec(-10.0..10.0f64, 4))
}

fn make(kind: u8, v: &[f64], dim: usize) -> Side {
    match kind {
        0 => Side::Natural,
        1 => Side::NotAKnot,
        2 => Side::First(v[..dim].to_vec()),
        _ => Side::Second(v[..dim].to_vec()),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: CASES, ..ProptestConfig::default() })]

    /// Natural: zero second derivative; first / second: the value given; not-a-knot: one
    /// cubic over the two end segments (its third derivative continuous), or the chord
    /// with two points.
    #[test]
    fn each_condition_holds_at_its_end(
        dim in 1..=4usize,
        points in prop::collection::vec(-10.0..10.0f64, 32),
        n in 2..=8usize,
        gaps in prop::option::of(prop::collection::vec(0.3..3.0f64, 8)),
        (a, va) in side(),
        (b, vb) in side(),
    ) {
        let mut batch = Batch::new(dim).unwrap();
        let end = End::Pair { start: make(a, &va, dim), end: make(b, &vb, dim) };
        batch.push(&points[..n * dim], end.clone(), &knots(n, gaps)).unwrap();
        let curves = solve(batch);
        let x = curves.knots(0);
        let scale = points.iter().chain(&va).chain(&vb).fold(1.0f64, |m, v| m.max(v.abs()))
            / (x[1] - x[0]).min(x[n - 1] - x[n - 2]).powi(3);
        for (kind, v, at, inner) in [(a, &va, x[0], 0), (b, &vb, x[n - 1], n.saturating_sub(3))] {
            let e = curves.eval(0, at);
            for c in 0..dim {
                match kind {
                    0 => prop_assert!(e.d2[c].abs() <= 1e-9 * scale, "{end:?}: d2 {}", e.d2[c]),
                    2 => prop_assert!((e.d1[c] - v[c]).abs() <= 1e-9 * scale, "{end:?}: d1 {}", e.d1[c]),
                    3 => prop_assert!((e.d2[c] - v[c]).abs() <= 1e-9 * scale, "{end:?}: d2 {}", e.d2[c]),
                    _ if n == 2 => {
                        let p = curves.points(0);
                        let chord = (p[dim + c] - p[c]) / (x[1] - x[0]);
                        prop_assert!((e.d1[c] - chord).abs() <= 1e-9 * scale);
                    }
                    _ => {
                        let (t0, t1) = (third(&curves, inner, c), third(&curves, inner + 1, c));
                        prop_assert!((t0 - t1).abs() <= 1e-7 * scale, "{end:?}: {t0} vs {t1}");
                    }
                }
            }
        }
    }

    /// On data monotone in each coordinate (flat runs included), pchip stays between the two
    /// points of every segment: no overshoot, anywhere.
    #[test]
    fn pchip_never_overshoots_monotone_data(
        dim in 1..=4usize,
        steps in prop::collection::vec(prop_oneof![Just(0.0), 0.0..5.0f64], 4 * 20),
        down in prop::collection::vec(any::<bool>(), 4),
        n in 2..=20usize,
        gaps in prop::option::of(prop::collection::vec(0.1..3.0f64, 20)),
    ) {
        let mut points = vec![0.0; n * dim];
        for c in 0..dim {
            for i in 1..n {
                let s = steps[i * 4 + c] * if down[c] { -1.0 } else { 1.0 };
                points[i * dim + c] = points[(i - 1) * dim + c] + s;
            }
        }
        let mut batch = Batch::new(dim).unwrap();
        batch.push(&points, End::Pchip, &knots(n, gaps)).unwrap();
        let curves = solve(batch);
        let x = curves.knots(0);
        for k in 0..n - 1 {
            for j in 0..=40 {
                let t = x[k] + (x[k + 1] - x[k]) * f64::from(j) / 40.0;
                let e = curves.eval(0, t);
                for c in 0..dim {
                    let (p0, p1) = (points[k * dim + c], points[(k + 1) * dim + c]);
                    let (lo, hi) = (p0.min(p1), p0.max(p1));
                    let slack = 1e-12 * (1.0 + hi.abs().max(lo.abs()));
                    prop_assert!(e.value[c] >= lo - slack && e.value[c] <= hi + slack,
                        "segment {k}: {} outside [{lo}, {hi}]", e.value[c]);
                }
            }
        }
    }

    /// Points on a straight line give that line, with akima and makima alike.
    #[test]
    fn akima_and_makima_reproduce_lines(
        dim in 1..=4usize,
        n in 2..=20usize,
        a in prop::collection::vec(-10.0..10.0f64, 4),
        b in prop::collection::vec(-10.0..10.0f64, 4),
        gaps in prop::option::of(prop::collection::vec(0.1..3.0f64, 20)),
    ) {
        let knots = knots(n, gaps);
        for end in [End::Akima, End::Makima] {
            let mut batch = Batch::new(dim).unwrap();
            let x: Vec<f64> = match &knots {
                Knots::Explicit(x) => x.clone(),
                _ => (0..n).map(|i| i as f64).collect(),
            };
            let (a, b) = (&a, &b);
            let points: Vec<f64> = x.iter().flat_map(|&t| (0..dim).map(move |c| a[c] + b[c] * t)).collect();
            batch.push(&points, end.clone(), &knots).unwrap();
            let curves = solve(batch);
            for j in 0..=50 {
                let t = x[0] + (x[n - 1] - x[0]) * f64::from(j) / 50.0;
                let e = curves.eval(0, t);
                for c in 0..dim {
                    let want = a[c] + b[c] * t;
                    prop_assert!((e.value[c] - want).abs() <= 1e-9 * (1.0 + want.abs()), "{end:?}");
                    prop_assert!((e.d1[c] - b[c]).abs() <= 1e-9 * (1.0 + b[c].abs()), "{end:?}");
                }
            }
        }
    }

    /// A step (flat, a jump, flat): makima stays within the step's two levels and keeps
    /// the flat runs flat; no ringing either side of the jump. (Each run needs two flat
    /// chords: with one, the ends' extrapolated chords, as SciPy's, tilt it: SciPy's makima
    /// gives 1.8e-4 at 0.05 on [0, 0, -0.01, -0.01].)
    #[test]
    fn makima_does_not_ring_on_a_step(
        before in 3..=10usize,
        after in 3..=10usize,
        low in -10.0..10.0f64,
        jump in prop_oneof![-10.0..-0.01f64, 0.01..10.0f64],
    ) {
        let n = before + after;
        let points: Vec<f64> = (0..n).map(|i| if i < before { low } else { low + jump }).collect();
        let mut batch = Batch::new(1).unwrap();
        batch.push(&points, End::Makima, &Knots::Uniform).unwrap();
        let curves = solve(batch);
        let (lo, hi) = (low.min(low + jump), low.max(low + jump));
        let slack = 1e-12 * (1.0 + lo.abs().max(hi.abs()));
        for j in 0..=20 * (n - 1) {
            let t = j as f64 / 20.0;
            let v = curves.eval(0, t).value[0];
            prop_assert!(v >= lo - slack && v <= hi + slack, "{v} at {t} outside [{lo}, {hi}]");
            // Away from the jump's segment, the runs are flat.
            if t <= (before - 1) as f64 - 1.0 || t >= before as f64 + 1.0 {
                let want = if t < before as f64 { low } else { low + jump };
                prop_assert!((v - want).abs() <= slack, "ringing: {v} at {t}");
            }
        }
    }
}
