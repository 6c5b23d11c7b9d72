//! `Curves::length`, `lengths` and `parameter_at_length` against SciPy: every case of
//! `fixtures/lengths.json` (made by `fixtures/make_lengths.py`, `quad` of |p'| over the
//! knots) must agree to 1e-10 relative.

use hermite::io::Defaults;
use serde_json::Value;

const TOLERANCE: f64 = 1e-10;

#[test]
fn lengths_agree_with_scipy_quad() {
    let text = std::fs::read_to_string("fixtures/lengths.json").expect("fixtures/lengths.json");
    let fixture: Value = serde_json::from_str(&text).expect("JSON");
    let cases = fixture["cases"].as_array().expect("cases");
    assert!(cases.len() > 100, "{} cases", cases.len());
    let mut bad = Vec::new();
    for case in cases {
        let name = case["name"].as_str().expect("name");
        let input = serde_json::json!({ "splines": [case["spline"].clone()] }).to_string();
        let batch = hermite::io::json::parse(&input, &Defaults::default()).expect(name);
        let curves = hermite::solve(batch);
        let want = case["length"].as_f64().expect("length");
        let got = curves.length(0);
        assert_eq!(curves.lengths(), [got]);
        if (got - want).abs() > TOLERANCE * want {
            bad.push(format!("{name}: {got} vs SciPy {want}"));
        }
    }
    assert!(
        bad.is_empty(),
        "{} of {} cases:\n{}",
        bad.len(),
        cases.len(),
        bad.join("\n")
    );
}

/// The parameter found for a length is where a fine polyline along the spline has walked
/// that length (an independent measure), and the whole polyline is the spline's length.
#[test]
fn parameter_at_length_lands_where_the_chords_say() {
    let text = std::fs::read_to_string("fixtures/lengths.json").expect("fixtures/lengths.json");
    let fixture: Value = serde_json::from_str(&text).expect("JSON");
    for case in fixture["cases"]
        .as_array()
        .expect("cases")
        .iter()
        .step_by(7)
    {
        let name = case["name"].as_str().expect("name");
        let input = serde_json::json!({ "splines": [case["spline"].clone()] }).to_string();
        let curves =
            hermite::solve(hermite::io::json::parse(&input, &Defaults::default()).unwrap());
        let total = curves.length(0);
        let x = curves.knots(0);
        let (first, last) = (x[0], x[x.len() - 1]);
        // Chord lengths of 200 000 steps: within (last - first)^2 / steps^2 relative.
        let steps = 200_000;
        let dim = curves.dim();
        let mut walked = 0.0;
        let mut prev = curves.eval(0, first).value;
        let mut next_target = 1;
        for i in 1..=steps {
            let t = first + (last - first) * i as f64 / steps as f64;
            let p = curves.eval(0, t).value;
            walked += (0..dim)
                .map(|c| (p[c] - prev[c]).powi(2))
                .sum::<f64>()
                .sqrt();
            prev = p;
            // At each quarter of the parameter range, the length found maps back to t.
            if i == next_target * steps / 4 && next_target < 4 {
                let found = curves.parameter_at_length(0, walked);
                let speed = (0..dim)
                    .map(|c| curves.eval(0, t).d1[c].powi(2))
                    .sum::<f64>()
                    .sqrt();
                if speed > 1e-3 * total / (last - first) {
                    assert!(
                        (found - t).abs() * speed <= 1e-6 * total,
                        "{name}: at length {walked} found {found}, chords say {t}"
                    );
                }
                next_target += 1;
            }
        }
        assert!(
            (walked - total).abs() <= 1e-7 * total,
            "{name}: chords {walked} vs {total}"
        );
        assert_eq!(curves.parameter_at_length(0, total), last);
        assert_eq!(curves.parameter_at_length(0, 0.0), first);
    }
}
