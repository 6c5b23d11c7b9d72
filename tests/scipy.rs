//! The f64 CPU solve and `Curves::eval` against SciPy (`CubicSpline`,
//! `CubicHermiteSpline`, `PchipInterpolator`, `Akima1DInterpolator`): every case of
//! `fixtures/scipy.json` and `fixtures/scipy_rules.json` (made by
//! `fixtures/make_fixtures.py`) must agree to 1e-12 relative to the data's magnitude.

use hermite::io::Defaults;
use serde_json::Value;

/// Relative tolerance: |got - want| <= TOLERANCE * scale, scale being the largest
/// magnitude of the quantity over the case.
const TOLERANCE: f64 = 1e-12;

/// A derivative whose largest value is below this fraction of the data's natural size
/// for it is zero in exact arithmetic (see `check_case`).
const VANISHING: f64 = 1e-9;

/// Scales never fall below this (a quantity that is zero throughout is compared absolutely).
const FLOOR: f64 = 1e-300;

fn numbers(v: &Value) -> Vec<f64> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect()
}

fn rows(v: &Value) -> Vec<Vec<f64>> {
    v.as_array()
        .expect("array of rows")
        .iter()
        .map(numbers)
        .collect()
}

fn scale_of<'a>(groups: impl IntoIterator<Item = &'a Vec<Vec<f64>>>) -> f64 {
    groups
        .into_iter()
        .flatten()
        .flatten()
        .fold(FLOOR, |m, v| m.max(v.abs()))
}

/// Checks one case; returns the descriptions of every mismatch.
fn check_case(case: &Value) -> Vec<String> {
    let mut bad = Vec::new();
    let text = serde_json::json!({ "splines": [case["spline"].clone()] }).to_string();
    let batch = match hermite::io::json::parse(&text, &Defaults::default()) {
        Ok(b) => b,
        Err(e) => return vec![format!("parse failed: {e}")],
    };
    let curves = hermite::solve(batch);
    if curves.len() != 1 {
        return vec![format!("{} splines, expected 1", curves.len())];
    }
    let dim = curves.dim();
    let x = numbers(&case["x"]);
    let slopes = rows(&case["slopes"]);
    let eval_x = numbers(&case["eval_x"]);
    let values = rows(&case["values"]);
    let d1 = rows(&case["d1"]);
    let d2 = rows(&case["d2"]);

    // A derivative that vanishes in exact arithmetic (d2 of a straight line) is, in SciPy's
    // output and ours, rounding noise of the size of the data: |P| / h for d1, |P| / h^2
    // for d2 (h the smallest knot gap). Only then is that magnitude its scale; a
    // derivative that does not vanish is judged against its own largest value.
    let x_scale = x.iter().fold(FLOOR, |m, v| m.max(v.abs()));
    let h_min = x
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(f64::INFINITY, f64::min);
    let v_scale = scale_of([&values]);
    let vanishing = |scale: f64, natural: f64| {
        if scale <= VANISHING * natural {
            natural
        } else {
            scale
        }
    };
    let d1_scale = vanishing(scale_of([&d1, &slopes]), v_scale / h_min);
    let d2_scale = vanishing(scale_of([&d2]), v_scale / (h_min * h_min));
    let mut compare = |what: &str, at: String, got: f64, want: f64, scale: f64| {
        // Written so that a NaN fails.
        let within = (got - want).abs() <= TOLERANCE * scale;
        if !within {
            bad.push(format!(
                "{what} {at}: got {got:e}, want {want:e} (diff {:e}, scale {scale:e})",
                (got - want).abs()
            ));
        }
    };

    let knots = curves.knots(0);
    if knots.len() != x.len() {
        return vec![format!("{} knots, expected {}", knots.len(), x.len())];
    }
    for (i, (&g, &w)) in knots.iter().zip(&x).enumerate() {
        compare("knot", format!("{i}"), g, w, x_scale);
    }
    let got_slopes = curves.slopes(0);
    if got_slopes.len() != slopes.len() * dim {
        return vec![format!(
            "{} slope values, expected {}",
            got_slopes.len(),
            slopes.len() * dim
        )];
    }
    for (i, want) in slopes.iter().enumerate() {
        assert_eq!(want.len(), dim, "fixture slope row {i} has the wrong width");
        for c in 0..dim {
            compare(
                "slope",
                format!("{i}[{c}]"),
                got_slopes[i * dim + c],
                want[c],
                d1_scale,
            );
        }
    }
    for (j, &t) in eval_x.iter().enumerate() {
        // An eval point that is one of SciPy's knots is evaluated at the crate's own knot
        // of that index: chordal and centripetal knots are sums that may round one ulp
        // apart, and the second derivative of a C1 spline jumps at a knot, so a one-ulp
        // shift would pick the other segment. Both sides take the segment to the right.
        let at_knot = x.iter().position(|&k| k == t);
        let t = at_knot.map_or(t, |k| knots[k]);
        let e = curves.eval(0, t);
        // A second derivative is the slopes' rounding divided by its segment's gap (it is
        // `6 (P1 - P0) / h² - (4 m0 + 2 m1) / h` at the start): in a segment much shorter
        // than the others its scale is the slopes' over that gap.
        let k = x.partition_point(|&v| v <= t).clamp(1, x.len() - 1) - 1;
        let d2_scale = d2_scale.max(d1_scale / (x[k + 1] - x[k]));
        for c in 0..dim {
            let at = format!("x={t} [{c}]");
            compare("value", at.clone(), e.value[c], values[j][c], v_scale);
            compare("d1", at.clone(), e.d1[c], d1[j][c], d1_scale);
            compare("d2", at, e.d2[c], d2[j][c], d2_scale);
        }
    }
    bad
}

/// Checks every case of `fixtures/NAME`; returns how many there were.
fn every_case_of(name: &str) -> usize {
    let path = format!("{}/fixtures/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).expect("the fixture is readable");
    let fixture: Value = serde_json::from_str(&text).expect("fixture is JSON");
    let cases = fixture["cases"].as_array().expect("cases");
    let mut failures = Vec::new();
    for case in cases {
        let name = case["name"].as_str().unwrap_or("?");
        let bad = check_case(case);
        if !bad.is_empty() {
            let shown: Vec<&String> = bad.iter().take(5).collect();
            failures.push(format!(
                "{name}: {} mismatches, first: {shown:#?}",
                bad.len()
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases differ from SciPy:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
    cases.len()
}

#[test]
fn every_case_matches_scipy() {
    let cases = every_case_of("scipy.json");
    assert!(cases > 100, "only {cases} cases in the fixture");
}

/// Per-end pairs (every pair x knots x dim, and 2 and 3 points), pchip, akima and makima on
/// monotone, flat, oscillating and sign-changing data, periodic with 2 points.
#[test]
fn every_slope_rule_matches_scipy() {
    let cases = every_case_of("scipy_rules.json");
    assert!(cases > 400, "only {cases} cases in the fixture");
}

/// The five-point example of DESIGN.md §1: the crate's solve gives its exact slopes, and
/// SciPy's, in the fixtures, agree.
#[test]
fn five_point_example_exact_in_the_crate_and_in_scipy() {
    let want = [
        [23.0 / 28.0, 9.0 / 4.0],
        [19.0 / 14.0, 1.5],
        [11.0 / 4.0, 0.75],
        [37.0 / 14.0, -1.5],
        [47.0 / 28.0, -15.0 / 4.0],
    ];
    let mut batch = hermite::Batch::new(2).unwrap();
    batch
        .push(
            &[0.0, 0.0, 1.0, 2.0, 3.0, 3.0, 6.0, 3.0, 8.0, 0.0],
            hermite::End::Natural,
            &hermite::Knots::Uniform,
        )
        .unwrap();
    let curves = hermite::solve(batch);
    let ours: Vec<[f64; 2]> = curves.slopes(0).chunks(2).map(|m| [m[0], m[1]]).collect();
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/scipy.json");
    let fixture: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let seed = fixture["cases"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == "seed-natural-uniform-d2-n5")
        .expect("the five-point case in the fixtures");
    let scipy = rows(&seed["slopes"]);
    assert_eq!((ours.len(), scipy.len()), (5, 5));
    for ((o, g), w) in ours.iter().zip(&scipy).zip(want) {
        for c in 0..2 {
            assert!((o[c] - w[c]).abs() < 1e-14, "crate: {o:?} vs {w:?}");
            assert!((g[c] - w[c]).abs() < 1e-14, "scipy: {g:?} vs {w:?}");
        }
    }
    let p = curves.eval(0, 0.5).value;
    assert!(
        (p[0] - 0.433_035_714_285_714_3).abs() < 1e-12 && (p[1] - 1.09375).abs() < 1e-12,
        "{p:?}"
    );
}
