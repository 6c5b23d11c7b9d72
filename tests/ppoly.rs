//! `hermite::PPoly` and `Curves`' calculus against SciPy's `PPoly`: every case of
//! `fixtures/ppoly.json` (made by `fixtures/make_ppoly.py`) — values of every derivative
//! order, derivative and antiderivative coefficients, integrals with and without
//! extrapolation, roots with every `discontinuity` x `extrapolate` — to 1e-12 relative to
//! the quantity's scale (roots: 1e-10 of the breakpoints' span), and bad input refused.

use hermite::io::Defaults;
use hermite::{Error, PPoly};
use serde_json::Value;

const TOLERANCE: f64 = 1e-12;
const ROOTS: f64 = 1e-10;

fn fixtures() -> Value {
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/ppoly.json"))
        .expect("fixtures/ppoly.json");
    serde_json::from_str(&text).expect("JSON")
}

/// Numbers, null read as NaN.
fn numbers(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().unwrap_or(f64::NAN))
        .collect()
}

fn close(got: &[f64], want: &[f64], what: &str) {
    assert_eq!(got.len(), want.len(), "{what}: lengths");
    let scale = want
        .iter()
        .filter(|v| v.is_finite())
        .fold(1e-300f64, |m, v| m.max(v.abs()));
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        if w.is_nan() {
            assert!(g.is_nan(), "{what}[{i}]: {g}, SciPy NaN");
        } else {
            assert!(
                (g - w).abs() <= TOLERANCE * scale,
                "{what}[{i}]: {g}, SciPy {w} (scale {scale:e})"
            );
        }
    }
}

fn ppoly(case: &Value) -> PPoly {
    let k = case["k"].as_u64().unwrap() as usize;
    let n = case["n"].as_u64().unwrap() as usize;
    PPoly::new(numbers(&case["c"]), numbers(&case["x"]), k, n).expect("a valid PPoly")
}

#[test]
fn ppoly_agrees_with_scipy() {
    let all = fixtures();
    for (ci, case) in all["ppoly"].as_array().unwrap().iter().enumerate() {
        let p = ppoly(case);
        let t = numbers(&case["t"]);
        let n = p.columns();
        for (nu, want) in case["values"].as_array().unwrap().iter().enumerate() {
            let mut out = vec![0.0; t.len() * n];
            p.eval(&t, nu, true, &mut out).unwrap();
            close(&out, &numbers(want), &format!("case {ci} values nu={nu}"));
        }
        for nu in [1usize, 2] {
            let d = p.derivative(nu);
            close(
                d.coefficients(),
                &numbers(&case["derivative"][nu.to_string()]),
                &format!("case {ci} derivative {nu}"),
            );
            let a = p.antiderivative(nu);
            close(
                a.coefficients(),
                &numbers(&case["antiderivative"][nu.to_string()]),
                &format!("case {ci} antiderivative {nu}"),
            );
        }
        let bounds = case["bounds"].as_array().unwrap();
        for (b, want) in bounds.iter().zip(case["integrals"].as_array().unwrap()) {
            let (lo, hi) = (b[0].as_f64().unwrap(), b[1].as_f64().unwrap());
            let ext = b[2].as_bool().unwrap();
            let mut out = vec![0.0; n];
            p.integrate(lo, hi, ext, &mut out).unwrap();
            close(&out, &numbers(want), &format!("case {ci} integral {b}"));
        }
        let y = case["y"].as_f64().unwrap();
        let span = p.breakpoints().iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for disc in [true, false] {
            for ext in [true, false] {
                let key = |b: bool| if b { "True" } else { "False" };
                let want = &case["roots"][format!("{},{}", key(disc), key(ext))];
                let got = p.solve(y, disc, ext);
                for col in 0..n {
                    let w = numbers(&want[col]);
                    let g = got.of(col);
                    let what = format!("case {ci} roots col {col} disc={disc} ext={ext}");
                    assert_eq!(g.len(), w.len(), "{what}: {g:?} against SciPy's {w:?}");
                    for (a, b) in g.iter().zip(&w) {
                        assert!(
                            (a.is_nan() && b.is_nan()) || (a - b).abs() <= ROOTS * span.max(1.0),
                            "{what}: {g:?} against SciPy's {w:?}"
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn curves_calculus_agrees_with_scipy() {
    let all = fixtures();
    for (ci, case) in all["curves"].as_array().unwrap().iter().enumerate() {
        let text = serde_json::json!({ "splines": [case["spline"].clone()] }).to_string();
        let curves = hermite::solve(hermite::io::json::parse(&text, &Defaults::default()).unwrap());
        let b = numbers(&case["bounds"]);
        let got = curves.integrate(0, b[0], b[1]).unwrap();
        close(
            &got,
            &numbers(&case["integral"]),
            &format!("curve {ci} integral"),
        );
        let ad = curves.antiderivative(0).unwrap();
        let x = curves.knots(0).to_vec();
        let mut at = vec![0.0; x.len() * 2];
        ad.eval(&x, 0, true, &mut at).unwrap();
        close(
            &at,
            &numbers(&case["antiderivative_at_knots"]),
            &format!("curve {ci} antiderivative"),
        );
        let dim = case["dim"].as_u64().unwrap() as usize;
        let value = case["value"].as_f64().unwrap();
        let roots = curves.roots(0, value, dim).unwrap();
        let want = numbers(&case["roots"]);
        assert_eq!(
            roots.len(),
            want.len(),
            "curve {ci}: {roots:?} against {want:?}"
        );
        for (g, w) in roots.iter().zip(&want) {
            assert!(
                (g - w).abs() <= ROOTS * 10.0,
                "curve {ci}: {roots:?} against {want:?}"
            );
        }
    }
}

#[test]
fn bad_input_is_refused_with_one_line() {
    /// Coefficients, breakpoints, order, columns, and a fragment of the refusal.
    type Case = (Vec<f64>, Vec<f64>, usize, usize, &'static str);
    let cases: Vec<Case> = vec![
        (vec![1.0], vec![0.0], 1, 1, "at least 2 breakpoints"),
        (vec![], vec![0.0, 1.0], 0, 1, "order"),
        (vec![1.0, 2.0, 3.0], vec![0.0, 1.0], 2, 1, "coefficients"),
        (
            vec![1.0, 2.0],
            vec![0.0, 2.0, 1.0],
            1,
            1,
            "increasing or decreasing",
        ),
        (
            vec![1.0, 2.0],
            vec![0.0, f64::NAN, 1.0],
            1,
            1,
            "increasing or decreasing",
        ),
    ];
    for (c, x, k, n, fragment) in cases {
        match PPoly::new(c, x, k, n) {
            Err(e @ Error::Invalid(_)) => {
                let text = e.to_string();
                assert!(text.contains(fragment) && !text.contains('\n'), "{text}");
            }
            other => panic!("{fragment}: {other:?}"),
        }
    }
    let p = PPoly::new(vec![1.0, 2.0], vec![0.0, 1.0, 2.0], 1, 1).unwrap();
    assert!(p.eval(&[0.5], 0, true, &mut [0.0; 2]).is_err());
    assert!(p.integrate(0.0, 1.0, true, &mut [0.0; 3]).is_err());
    let e = hermite::ppoly::entry(7, p.integrate(0.0, 1.0, true, &mut []).unwrap_err());
    assert!(e.to_string().starts_with("spline 7: "), "{e}");
    // NaN bounds and parameters give NaN, as in SciPy.
    let mut v = [0.0];
    p.integrate(f64::NAN, 1.0, true, &mut v).unwrap();
    assert!(v[0].is_nan());
    p.eval(&[f64::NAN], 0, true, &mut v).unwrap();
    assert!(v[0].is_nan());
    // Curves: a spline or coordinate that is not there.
    let text = r#"{"splines": [{"points": [[0, 0], [1, 1], [2, 0]]}]}"#;
    let curves = hermite::solve(hermite::io::json::parse(text, &Defaults::default()).unwrap());
    assert!(curves.integrate(1, 0.0, 1.0).is_err());
    assert!(curves.roots(0, 0.5, 2).is_err());
}

/// Degree 3 to 19 with random coefficients: every root found is a root (the residual
/// over the derivative, as SciPy's own test measures it); up to degree 10, the roots of a
/// product of known linear factors are all found.
#[test]
fn high_degree_roots_are_roots() {
    let mut state = 12345u64;
    let mut random = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    for degree in 3..20 {
        let c: Vec<f64> = (0..=degree).map(|_| random()).collect();
        let mut found = Vec::new();
        hermite::ppoly::real_roots(&c, &mut found);
        for &r in &found {
            let f = hermite::ppoly::poly(&c, r, 0);
            let df = hermite::ppoly::poly(&c, r, 1);
            assert!(
                (f / df).abs() < 1e-7,
                "degree {degree}: root {r}: f {f}, f' {df}"
            );
        }
        if degree > 10 {
            continue; // Products of more close factors are ill-conditioned.
        }
        // (s - r_0)(s - r_1)... with the r_i spread over [-0.9, 0.9): its roots, all of them.
        let wanted: Vec<f64> = (0..degree)
            .map(|i| -0.9 + 1.8 * i as f64 / degree as f64)
            .collect();
        let mut poly = vec![1.0];
        for &r in &wanted {
            let mut next = vec![0.0; poly.len() + 1];
            for (j, &a) in poly.iter().enumerate() {
                next[j] += a;
                next[j + 1] -= a * r;
            }
            poly = next;
        }
        found.clear();
        hermite::ppoly::real_roots(&poly, &mut found);
        assert_eq!(found.len(), wanted.len(), "degree {degree}: {found:?}");
        for (g, w) in found.iter().zip(&wanted) {
            assert!((g - w).abs() < 1e-6, "degree {degree}: {found:?}");
        }
    }
}

/// Values beyond the f32 range: the f64 reference takes them (SciPy's float64 range), the
/// f32 evaluators refuse them with the one-line error naming the spline and the point.
#[test]
fn f64_takes_values_that_f32_refuses() {
    use hermite::{Batch, Derivatives, End, Knots, Sampling};
    let mut batch = Batch::new(1).unwrap();
    batch
        .push(&[0.0, 1.0, 2.0], End::Natural, &Knots::Uniform)
        .unwrap();
    batch
        .push(&[0.0, 1e200, -3e200, 1e200], End::Natural, &Knots::Uniform)
        .unwrap();
    let curves = hermite::solve(batch);
    let sampling = Sampling::per_segment(4);
    let reference = hermite::cpu::reference(&curves, &sampling, Derivatives::None).unwrap();
    assert!(reference.points.iter().all(|v| v.is_finite()));
    let e = hermite::cpu::evaluate(&curves, &sampling, Derivatives::None).unwrap_err();
    let text = e.to_string();
    assert!(
        text.starts_with("spline 1: point 1 (1e200) is beyond the f32 range"),
        "{text}"
    );
}
