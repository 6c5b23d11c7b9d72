//! The library as a dependency sees it: no command-line crates in its tree without the
//! default `cli` feature, and its samples know their layout.

use hermite::{Batch, Derivatives, End, Knots, Sampling};

mod common;

use common::random;

/// The crates a library user does not want from a spline library.
const COMMAND_LINE_CRATES: [&str; 4] = ["clap", "ctrlc", "env_logger", "indicatif"];

/// The normal dependency tree of this package, one crate name per line.
fn tree(features: &[&str]) -> Vec<String> {
    let mut args = vec![
        "tree",
        "--locked",
        "--offline",
        "-e",
        "normal",
        "--prefix",
        "none",
    ];
    args.extend_from_slice(features);
    let out = std::process::Command::new(env!("CARGO"))
        .args(&args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("cargo runs");
    assert!(
        out.status.success(),
        "cargo tree failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .filter_map(|l| l.split_whitespace().next().map(str::to_owned))
        .collect()
}

#[test]
fn without_default_features_no_command_line_crates() {
    let library = tree(&["--no-default-features"]);
    assert!(library.iter().any(|c| c == "wgpu"), "{library:?}");
    for c in COMMAND_LINE_CRATES {
        assert!(!library.iter().any(|l| l == c), "{c} in the library's tree");
    }
    // The command still has them (so the check above can see them when they leak).
    let command = tree(&[]);
    for c in COMMAND_LINE_CRATES {
        assert!(
            command.iter().any(|l| l == c),
            "{c} missing from the command's tree"
        );
    }
}

/// `check::compare` refuses samples whose layout is not the curves' (another S, another
/// batch, a doctored offset) instead of misreading them.
#[test]
fn compare_refuses_a_mismatched_layout() {
    let mut batch = Batch::new(2).unwrap();
    batch
        .push(
            &[0.0, 0.0, 1.0, 2.0, 3.0, 3.0],
            End::Natural,
            &Knots::Uniform,
        )
        .unwrap();
    let curves = hermite::solve(batch.clone());
    let samples =
        hermite::cpu::evaluate(&curves, &Sampling::per_segment(8), Derivatives::First).unwrap();
    assert!(hermite::check::compare(&curves, &samples).unwrap().passed());
    let mut wrong = samples.clone();
    wrong.layout.sampling = Sampling::per_segment(4);
    let e = hermite::check::compare(&curves, &wrong)
        .unwrap_err()
        .to_string();
    assert!(e.contains("do not match"), "{e}");
    batch
        .push(&[0.0, 0.0, 1.0, 1.0], End::Natural, &Knots::Uniform)
        .unwrap();
    let other = hermite::solve(batch);
    assert!(hermite::check::compare(&other, &samples).is_err());
    let mut short = samples.clone();
    short.points.pop();
    assert!(hermite::check::compare(&curves, &short).is_err());
    let mut missing = samples;
    missing.derivatives = None;
    assert!(hermite::check::compare(&curves, &missing).is_err());
}

/// Second derivatives, from the reference and from the f32 path, are those of
/// `Curves::eval` at each sample's parameter, for every end condition and knot spacing.
#[test]
fn second_derivatives_are_the_curves_own() {
    for dim in 1..=4 {
        let curves = hermite::solve(random::mixed(dim, 48, 9 + dim as u64));
        let sampling = Sampling::per_segment(5);
        let reference = hermite::cpu::reference(&curves, &sampling, Derivatives::Second).unwrap();
        let fast = hermite::cpu::evaluate(&curves, &sampling, Derivatives::Second).unwrap();
        assert!(
            hermite::check::compare(&curves, &fast).unwrap().passed(),
            "dim {dim}"
        );
        let d2 = reference.second_derivatives.as_ref().unwrap();
        for s in 0..curves.len() {
            for (i, (k, t)) in reference.layout.parameters(&curves, s).enumerate() {
                let want = curves.eval(s, t).d2;
                let at = (reference.layout.offsets[s] + i) * dim;
                let scale = hermite::check::second_derivative_scale(&curves, s, k);
                for c in 0..dim {
                    let err = (d2[at + c] - want[c]).abs() / scale;
                    assert!(err < 1e-12, "dim {dim}, spline {s}, sample {i}: {err:e}");
                }
            }
        }
    }
}

/// At given parameters the reference is `Curves::eval` (extend: the end cubics continue,
/// periodic splines wrap), clamp gives the end values, nan gives NaN outside the knots;
/// parameters for the wrong number of splines are refused.
#[test]
fn given_parameters_are_curves_eval() {
    use hermite::{Extrapolate, Parameters};
    let curves = hermite::solve(random::mixed(2, 24, 5));
    let lists: Vec<Vec<f64>> = (0..curves.len())
        .map(|s| {
            let x = curves.knots(s);
            let (a, b) = (x[0], x[x.len() - 1]);
            vec![a, b, (a + b) / 2.0, a - (b - a), b + 0.5, x[1]]
        })
        .collect();
    let parameters = Parameters::from_lists(&lists).unwrap();
    for mode in [Extrapolate::Extend, Extrapolate::Clamp, Extrapolate::Nan] {
        let sampling = Sampling::at(parameters.clone(), mode);
        let r = hermite::cpu::reference(&curves, &sampling, Derivatives::Second).unwrap();
        for (s, list) in lists.iter().enumerate() {
            let x = curves.knots(s);
            let (a, b) = (x[0], x[x.len() - 1]);
            for (i, &t) in list.iter().enumerate() {
                let outside = t < a || t > b;
                let at = (r.layout.offsets[s] + i) * 2;
                let got = [
                    &r.points,
                    r.derivatives.as_ref().unwrap(),
                    r.second_derivatives.as_ref().unwrap(),
                ];
                let closed = curves.is_closed(s);
                if mode == Extrapolate::Nan && outside && !closed {
                    assert!(
                        got.iter().all(|g| g[at].is_nan() && g[at + 1].is_nan()),
                        "spline {s}, t = {t}"
                    );
                    continue;
                }
                let e = match mode {
                    Extrapolate::Clamp if !closed => curves.eval(s, t.clamp(a, b)),
                    _ => curves.eval(s, t),
                };
                for (g, w) in got.iter().zip([e.value, e.d1, e.d2]) {
                    for c in 0..2 {
                        let tol = 1e-9 * w[c].abs().max(1.0);
                        assert!(
                            (g[at + c] - w[c]).abs() <= tol,
                            "spline {s}, t = {t}, {mode:?}: {} vs {}",
                            g[at + c],
                            w[c]
                        );
                    }
                }
            }
        }
        let samples = hermite::cpu::evaluate(&curves, &sampling, Derivatives::Second).unwrap();
        assert!(
            hermite::check::compare(&curves, &samples).unwrap().passed(),
            "{mode:?}"
        );
    }
    let short = Parameters::from_lists(&lists[..3]).unwrap();
    let e = hermite::cpu::evaluate(
        &curves,
        &Sampling::at(short, Extrapolate::Extend),
        Derivatives::None,
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("3 splines") && e.contains("24"), "{e}");
    assert!(Parameters::from_lists(&[vec![0.0, f64::NAN]]).is_err());
}

/// Sampling by tolerance keeps every polyline within the tolerance of its curve (checked
/// densely in f64), on every end condition and knot spacing, dims 1 to 4, and on
/// near-straight, cusp-like, tiny and huge segments; finer tolerances never give fewer
/// samples.
#[test]
fn tolerance_bound_holds_everywhere() {
    let cases = common::tolerance_cases();
    for (what, batch, tolerances) in cases {
        let curves = hermite::solve(batch);
        let mut last = 0;
        for t in tolerances {
            let layout =
                hermite::Layout::new(&curves, &Sampling::Tolerance(t), Derivatives::None).unwrap();
            let (far, spline) = hermite::check::polyline_distance(&curves, &layout).unwrap();
            assert!(
                far <= t * (1.0 + 1e-9),
                "{what}, T = {t:e}: distance {far:e} at spline {spline}"
            );
            assert!(
                layout.len() >= last,
                "{what}, T = {t:e}: fewer samples than at a coarser T"
            );
            last = layout.len();
        }
    }
}

/// Positions within a tolerance come from the walk that placed them (no second
/// evaluation); they are the fast path's positions at the placed parameters, as the path
/// that also forms derivatives evaluates them, to f32 rounding, in dims 1 to 4.
#[test]
fn placed_positions_are_the_curves_at_the_placed_parameters() {
    for (what, batch, tolerances) in common::tolerance_cases() {
        let curves = hermite::solve(batch);
        let t = tolerances[tolerances.len() / 2];
        let sampling = Sampling::Tolerance(t);
        let placed = hermite::cpu::evaluate(&curves, &sampling, Derivatives::None).unwrap();
        let evaluated = hermite::cpu::evaluate(&curves, &sampling, Derivatives::First).unwrap();
        assert_eq!(placed.layout.offsets, evaluated.layout.offsets, "{what}");
        assert_eq!(placed.points.len(), evaluated.points.len(), "{what}");
        for s in 0..curves.len() {
            let size = curves
                .points(s)
                .iter()
                .fold(0f32, |m, &v| m.max(v.abs() as f32));
            for (a, b) in placed.spline(s).iter().zip(evaluated.spline(s)) {
                assert!(
                    (a - b).abs() <= 4.0 * f32::EPSILON * size,
                    "{what}, T = {t:e}, spline {s}: {a} against {b}"
                );
            }
        }
    }
}
