//! Property tests of the f64 solve (DESIGN §1): interpolation, continuity, the end
//! conditions, cubic reproduction; and that parsing arbitrary input never panics and every
//! batch it accepts evaluates to finite samples.

mod common;

use common::random::ENDS as END_NAMES;
use hermite::basis::{bases_d1, bases_d2, combine};
use hermite::io::Defaults;
use hermite::{Batch, Curves, Derivatives, End, Knots, Sampling, solve};
use proptest::prelude::*;
use proptest::test_runner::TestCaseError;

/// Cases per property: bounded so the suite stays fast on 2 cores.
const CASES: u32 = 64;

/// Relative tolerance for identities that hold to rounding (interpolation, copies).
const EXACT: f64 = 1e-12;

/// Relative tolerance for continuity of derivatives across a knot: the two sides come from
/// different segments and from slopes solved in f64, so they agree to rounding amplified by
/// the solve's conditioning (observed below 1e-14; a wrong row gives O(1) jumps).
const SMOOTH: f64 = 1e-11;

const PERIODIC: usize = 3;
const KNOT_NAMES: [&str; 4] = ["uniform", "chordal", "centripetal", "explicit"];

/// One random valid spline.
#[derive(Debug, Clone)]
struct Spec {
    dim: usize,
    points: Vec<f64>,
    end: End,
    knots: Knots,
}

impl Spec {
    fn n(&self) -> usize {
        self.points.len() / self.dim
    }

    fn solve(&self) -> Curves {
        let mut batch = Batch::new(self.dim).expect("dim 1 to 4");
        batch
            .push(&self.points, self.end.clone(), &self.knots)
            .expect("generated splines are valid");
        solve(batch)
    }
}

/// Moves points apart so that consecutive ones (and, for a closed curve, the last and the
/// first) are at least 1e-3 apart: chordal and centripetal knots need distinct points.
fn separate(points: &mut [f64], dim: usize, closed: bool) {
    let n = points.len() / dim;
    let dist = |p: &[f64], a: usize, b: usize| -> f64 {
        (0..dim)
            .map(|c| (p[a * dim + c] - p[b * dim + c]).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    for i in 1..n {
        loop {
            let close_prev = dist(points, i, i - 1) < 1e-3;
            let close_first = closed && i == n - 1 && dist(points, i, 0) < 1e-3;
            if !(close_prev || close_first) {
                break;
            }
            points[i * dim] += 1.0;
        }
    }
}

/// Random valid splines: dim 1..=4, 2..=20 points (3..=20 periodic), every end condition
/// and every knot spacing, values in [-100, 100], explicit knot gaps in [0.1, 3].
fn spec_with(ends: &'static [usize]) -> impl Strategy<Value = Spec> {
    (1..=4usize, prop::sample::select(ends), 0..4usize)
        .prop_flat_map(|(dim, e, k)| {
            let min = if e == PERIODIC { 3 } else { 2 };
            (Just(dim), Just(e), Just(k), min..=20usize)
        })
        .prop_flat_map(|(dim, e, k, n)| {
            let count = n + usize::from(e == PERIODIC);
            (
                (Just(dim), Just(e), Just(k)),
                prop::collection::vec(-100.0..100.0f64, n * dim),
                prop::collection::vec(-100.0..100.0f64, dim),
                prop::collection::vec(-100.0..100.0f64, dim),
                prop::collection::vec(-100.0..100.0f64, n * dim),
                -50.0..50.0f64,
                prop::collection::vec(0.1..3.0f64, count - 1),
            )
        })
        .prop_map(
            |((dim, e, k), mut points, start, end, tangents, x0, gaps)| {
                separate(&mut points, dim, e == PERIODIC);
                let vector = |v: &[f64]| -> [f64; 4] {
                    std::array::from_fn(|c| v.get(c).copied().unwrap_or(0.0))
                };
                let end = match END_NAMES[e] {
                    "clamped" => End::Clamped {
                        start: vector(&start),
                        end: vector(&end),
                    },
                    "tangents" => End::Tangents(tangents),
                    name => End::from_name(name).unwrap(),
                };
                let knots = match KNOT_NAMES[k] {
                    "explicit" => {
                        let mut x = vec![x0];
                        for g in gaps {
                            x.push(x[x.len() - 1] + g);
                        }
                        Knots::Explicit(x)
                    }
                    name => Knots::from_name(name).unwrap(),
                };
                Spec {
                    dim,
                    points,
                    end,
                    knots,
                }
            },
        )
}

const ALL_ENDS: &[usize] = &[0, 1, 2, 3, 4, 5];
const C2_ENDS: &[usize] = &[0, 1, 2, 3];

fn spec() -> impl Strategy<Value = Spec> {
    spec_with(ALL_ENDS)
}

/// Control data of segment `k` of spline 0, one coordinate: `(p0, h m0, h m1, p1, h)`.
fn control(curves: &Curves, k: usize, c: usize) -> (f64, f64, f64, f64, f64) {
    let (x, p, m, d) = (
        curves.knots(0),
        curves.points(0),
        curves.slopes(0),
        curves.dim(),
    );
    let h = x[k + 1] - x[k];
    (
        p[k * d + c],
        h * m[k * d + c],
        h * m[(k + 1) * d + c],
        p[(k + 1) * d + c],
        h,
    )
}

/// First, second and third derivative (with respect to the knot parameter) of segment `k`,
/// coordinate `c`, at local parameter `u`, from the segment's formula.
fn derivatives(curves: &Curves, k: usize, c: usize, u: f64) -> [f64; 3] {
    let (p0, d0, d1, p1, h) = control(curves, k, c);
    [
        combine(bases_d1(u), p0, d0, d1, p1) / h,
        combine(bases_d2(u), p0, d0, d1, p1) / (h * h),
        // H0''' = 12, H1''' = 6, H2''' = 6, H3''' = -12.
        combine([12.0, 6.0, 6.0, -12.0], p0, d0, d1, p1) / (h * h * h),
    ]
}

/// The magnitude of segment `k`'s j-th derivative implied by its control data: rounding
/// errors in a derivative computed from the segment scale with this.
fn segment_scale(curves: &Curves, k: usize, c: usize, order: i32) -> f64 {
    let (p0, d0, d1, p1, h) = control(curves, k, c);
    (p0.abs() + p1.abs() + d0.abs() + d1.abs()) / h.powi(order) + f64::MIN_POSITIVE
}

fn close(got: f64, want: f64, tol: f64, scale: f64, what: &str) -> Result<(), TestCaseError> {
    prop_assert!(
        (got - want).abs() <= tol * scale,
        "{}: got {:e}, want {:e} (diff {:e}, allowed {:e})",
        what,
        got,
        want,
        (got - want).abs(),
        tol * scale
    );
    Ok(())
}

/// Knot `i`'s derivative of the given order agrees from its left and right segments.
fn continuous_at(
    curves: &Curves,
    left: usize,
    right: usize,
    order: usize,
) -> Result<(), TestCaseError> {
    for c in 0..curves.dim() {
        let a = derivatives(curves, left, c, 1.0)[order - 1];
        let b = derivatives(curves, right, c, 0.0)[order - 1];
        let scale = segment_scale(curves, left, c, order as i32).max(segment_scale(
            curves,
            right,
            c,
            order as i32,
        ));
        close(
            a,
            b,
            SMOOTH,
            scale,
            &format!(
                "derivative {order} at the knot between segments {left} and {right}, coordinate {c}"
            ),
        )?;
    }
    Ok(())
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(f64::MIN_POSITIVE, |m, x| m.max(x.abs()))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(CASES))]

    /// The knots are those asked for: `i`, cumulative (square-root) chord lengths, or the
    /// given array; one more than the points for a periodic spline.
    #[test]
    fn knots_are_as_asked(spec in spec()) {
        let curves = spec.solve();
        let (n, d) = (spec.n(), spec.dim);
        let closed = spec.end.is_closed();
        prop_assert_eq!(curves.is_closed(0), closed);
        let x = curves.knots(0);
        prop_assert_eq!(x.len(), n + usize::from(closed));
        prop_assert_eq!(curves.segments(0), x.len() - 1);
        let want: Vec<f64> = match &spec.knots {
            Knots::Uniform => (0..x.len()).map(|i| i as f64).collect(),
            Knots::Explicit(v) => v.clone(),
            k => {
                let mut w = vec![0.0];
                for i in 1..x.len() {
                    let (a, b) = (i - 1, i % n);
                    let chord = (0..d)
                        .map(|c| (spec.points[b * d + c] - spec.points[a * d + c]).powi(2))
                        .sum::<f64>()
                        .sqrt();
                    let step = if matches!(k, Knots::Chordal) { chord } else { chord.sqrt() };
                    w.push(w[i - 1] + step);
                }
                w
            }
        };
        let scale = max_abs(&want);
        for (i, (&g, &w)) in x.iter().zip(&want).enumerate() {
            close(g, w, EXACT, scale, &format!("knot {i}"))?;
        }
    }

    /// The spline passes through every point at its knot (and a closed one returns to its
    /// first point at the last knot).
    #[test]
    fn interpolates_every_knot(spec in spec()) {
        let curves = spec.solve();
        let (n, d) = (spec.n(), spec.dim);
        let x = curves.knots(0).to_vec();
        let scale = max_abs(&spec.points);
        for (i, &xi) in x.iter().enumerate() {
            let e = curves.eval(0, xi);
            for c in 0..d {
                let want = spec.points[(i % n) * d + c];
                close(e.value[c], want, EXACT, scale, &format!("value at knot {i}, coordinate {c}"))?;
            }
        }
    }

    /// Natural, clamped, not-a-knot and periodic splines are C2 at every interior knot
    /// (periodic: also where the loop closes).
    #[test]
    fn c2_at_interior_knots(spec in spec_with(C2_ENDS)) {
        let curves = spec.solve();
        let segments = curves.segments(0);
        for k in 1..segments {
            continuous_at(&curves, k - 1, k, 1)?;
            continuous_at(&curves, k - 1, k, 2)?;
        }
        if spec.end.is_closed() {
            continuous_at(&curves, segments - 1, 0, 1)?;
            continuous_at(&curves, segments - 1, 0, 2)?;
        }
    }

    /// Catmull-Rom and explicit tangents are C1: both sides of every knot have its slope.
    #[test]
    fn c1_for_hermite_ends(spec in spec_with(&[4, 5])) {
        let curves = spec.solve();
        let (m, d) = (curves.slopes(0).to_vec(), curves.dim());
        for k in 1..curves.segments(0) {
            continuous_at(&curves, k - 1, k, 1)?;
            for c in 0..d {
                let scale = segment_scale(&curves, k, c, 1);
                close(derivatives(&curves, k, c, 0.0)[0], m[k * d + c], EXACT, scale, "slope from the right")?;
                close(derivatives(&curves, k - 1, c, 1.0)[0], m[k * d + c], EXACT, scale, "slope from the left")?;
            }
        }
        if let End::Tangents(t) = &spec.end {
            for (i, (&g, &w)) in m.iter().zip(t).enumerate() {
                prop_assert_eq!(g, w, "tangent {} is not the one given", i / d);
            }
        }
    }

    /// Natural: the second derivative vanishes at both ends.
    #[test]
    fn natural_ends_are_straight(spec in spec_with(&[0])) {
        let curves = spec.solve();
        let last = curves.segments(0) - 1;
        for c in 0..curves.dim() {
            let start = derivatives(&curves, 0, c, 0.0)[1];
            let end = derivatives(&curves, last, c, 1.0)[1];
            close(start, 0.0, SMOOTH, segment_scale(&curves, 0, c, 2), "second derivative at the start")?;
            close(end, 0.0, SMOOTH, segment_scale(&curves, last, c, 2), "second derivative at the end")?;
        }
    }

    /// Clamped: the end slopes are the given tangents.
    #[test]
    fn clamped_ends_have_the_given_slopes(spec in spec_with(&[1])) {
        let curves = spec.solve();
        let End::Clamped { start, end } = spec.end else { unreachable!() };
        let (m, d, n) = (curves.slopes(0), spec.dim, spec.n());
        let last = curves.segments(0) - 1;
        for c in 0..d {
            prop_assert_eq!(m[c], start[c]);
            prop_assert_eq!(m[(n - 1) * d + c], end[c]);
            let scale = start[c].abs().max(end[c].abs()) + segment_scale(&curves, 0, c, 1) + segment_scale(&curves, last, c, 1);
            close(curves.eval(0, curves.knots(0)[0]).d1[c], start[c], EXACT, scale, "d1 at the start")?;
            close(derivatives(&curves, last, c, 1.0)[0], end[c], EXACT, scale, "d1 at the end")?;
        }
    }

    /// Not-a-knot: the third derivative is continuous at x_1 and x_{n-2} (n >= 4; n = 3 is
    /// one parabola, n = 2 a line).
    #[test]
    fn not_a_knot_third_derivative(spec in spec_with(&[2])) {
        let curves = spec.solve();
        let n = spec.n();
        if n >= 3 {
            continuous_at(&curves, 0, 1, 3)?;
            continuous_at(&curves, n - 3, n - 2, 3)?;
        }
        if n <= 3 {
            // One parabola (n = 3) or a line (n = 2): the third derivative is zero.
            for k in 0..curves.segments(0) {
                for c in 0..spec.dim {
                    close(derivatives(&curves, k, c, 0.5)[2], 0.0, SMOOTH, segment_scale(&curves, k, c, 3), "third derivative")?;
                }
            }
        }
    }

    /// Periodic: value, first and second derivative agree where the loop closes, and
    /// evaluation wraps around.
    #[test]
    fn periodic_closes_smoothly(spec in spec_with(&[PERIODIC])) {
        let curves = spec.solve();
        let x = curves.knots(0).to_vec();
        let (m, p, d) = (curves.slopes(0), curves.points(0), spec.dim);
        let nodes = x.len();
        let last = curves.segments(0) - 1;
        let scale = max_abs(&spec.points);
        for c in 0..d {
            prop_assert_eq!(p[(nodes - 1) * d + c], p[c], "last node is not the first point");
            close(m[(nodes - 1) * d + c], m[c], EXACT, max_abs(m), "slope where the loop closes")?;
            let (p0, d0, d1, p1, _) = control(&curves, last, c);
            close(combine(hermite::basis::bases(1.0), p0, d0, d1, p1), p[c], EXACT, scale, "value where the loop closes")?;
        }
        continuous_at(&curves, last, 0, 1)?;
        continuous_at(&curves, last, 0, 2)?;
        let (a, b) = (curves.eval(0, x[0]), curves.eval(0, x[nodes - 1]));
        let period = x[nodes - 1] - x[0];
        let inside = curves.eval(0, x[0] + 0.37 * period);
        let outside = curves.eval(0, x[0] + 2.37 * period);
        for c in 0..d {
            close(a.value[c], b.value[c], EXACT, scale, "eval at x_0 vs x_n")?;
            close(inside.value[c], outside.value[c], 1e-9, scale, "eval one period later")?;
        }
    }

    /// Catmull-Rom slopes are the central differences, one-sided at the ends.
    #[test]
    fn catmull_rom_slopes_are_central_differences(spec in spec_with(&[4])) {
        let curves = spec.solve();
        let (x, m, p, d, n) = (curves.knots(0), curves.slopes(0), &spec.points, spec.dim, spec.n());
        let scale = max_abs(m);
        for i in 0..n {
            let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
            for c in 0..d {
                let want = (p[b * d + c] - p[a * d + c]) / (x[b] - x[a]);
                close(m[i * d + c], want, EXACT, scale, &format!("slope {i}, coordinate {c}"))?;
            }
        }
    }

    /// Not-a-knot reproduces any cubic polynomial exactly (as does clamped with the cubic's
    /// end derivatives).
    #[test]
    fn not_a_knot_reproduces_cubics(
        dim in 1..=4usize,
        coefficients in prop::collection::vec(-5.0..5.0f64, 16),
        x0 in -10.0..10.0f64,
        gaps in prop::collection::vec(0.1..3.0f64, 3..20),
        at in prop::collection::vec(0.0..1.0f64, 10),
        clamped in any::<bool>(),
    ) {
        let mut x = vec![x0];
        for g in &gaps {
            x.push(x[x.len() - 1] + g);
        }
        let f = |c: usize, t: f64| {
            let k = &coefficients[4 * c..4 * c + 4];
            [
                k[0] + t * (k[1] + t * (k[2] + t * k[3])),
                k[1] + t * (2.0 * k[2] + t * 3.0 * k[3]),
                2.0 * k[2] + 6.0 * t * k[3],
            ]
        };
        let points: Vec<f64> = x.iter().flat_map(|&t| (0..dim).map(move |c| f(c, t)[0])).collect();
        let (first, last) = (x[0], x[x.len() - 1]);
        let end = if clamped {
            End::Clamped {
                start: std::array::from_fn(|c| if c < dim { f(c, first)[1] } else { 0.0 }),
                end: std::array::from_fn(|c| if c < dim { f(c, last)[1] } else { 0.0 }),
            }
        } else {
            End::NotAKnot
        };
        let spec = Spec { dim, points, end, knots: Knots::Explicit(x.clone()) };
        let curves = spec.solve();
        let mut scales = [[f64::MIN_POSITIVE; 3]; 4];
        for &t in &x {
            for (c, s) in scales.iter_mut().enumerate().take(dim) {
                let v = f(c, t);
                for j in 0..3 {
                    s[j] = s[j].max(v[j].abs());
                }
            }
        }
        for &a in &at {
            let t = first + a * (last - first);
            let e = curves.eval(0, t);
            for (c, scale) in scales.iter().enumerate().take(dim) {
                let want = f(c, t);
                let span = last - first;
                close(e.value[c], want[0], 1e-9, scale[0], &format!("value at {t}, coordinate {c}"))?;
                close(e.d1[c], want[1], 1e-9, scale[1] + scale[0] / span, &format!("d1 at {t}, coordinate {c}"))?;
                close(e.d2[c], want[2], 1e-8, scale[2] + scale[0] / (span * span), &format!("d2 at {t}, coordinate {c}"))?;
            }
        }
    }

    /// Parsing arbitrary text never panics; whatever is accepted evaluates to finite samples.
    #[test]
    fn arbitrary_text_never_panics(text in "\\PC{0,200}", end in 0..5usize, knots in 0..3usize) {
        let defaults = defaults(end, knots);
        for batch in [
            hermite::io::json::parse(&text, &defaults),
            hermite::io::csv::parse(&text, &defaults),
        ].into_iter().flatten() {
            finite_samples(batch)?;
        }
    }

    /// Token soup that looks like input JSON never panics the parser.
    #[test]
    fn json_token_soup_never_panics(tokens in prop::collection::vec(prop::sample::select(JSON_TOKENS), 0..80)) {
        let text = tokens.concat();
        if let Ok(batch) = hermite::io::json::parse(&text, &Defaults::default()) {
            finite_samples(batch)?;
        }
    }

    /// Random input structures (right and wrong keys, dimensions, counts, names and
    /// numbers): parsing never panics; an accepted batch evaluates to finite samples.
    #[test]
    fn json_structures_never_panic(file in json_file(), end in 0..5usize, knots in 0..3usize) {
        let text = file.to_string();
        if let Ok(batch) = hermite::io::json::parse(&text, &defaults(end, knots)) {
            finite_samples(batch)?;
        }
    }

    /// Random CSV rows (labels, widths, numbers, `nan`, `inf`, junk, a header): parsing
    /// never panics; an accepted batch evaluates to finite samples.
    #[test]
    fn csv_rows_never_panic(
        header in any::<bool>(),
        width in prop_oneof![8 => 1..=4usize, 1 => 0..=5usize],
        splines in prop::collection::vec(
            (
                prop::bool::weighted(0.05),
                prop::collection::vec(
                    (prop::option::weighted(0.03, 0..=5usize), prop::collection::vec(csv_token(), 5)),
                    1..12,
                ),
            ),
            0..5,
        ),
        end in 0..5usize,
        knots in 0..3usize,
    ) {
        let mut text = String::new();
        if header {
            text.push_str("spline,x,y\n");
        }
        for (i, (reuse, rows)) in splines.iter().enumerate() {
            // Each spline's rows are contiguous, but a label is now and then reused.
            let label = if *reuse { "s0".to_string() } else { format!("s{i}") };
            for (other_width, values) in rows {
                text.push_str(&label);
                for v in &values[..other_width.unwrap_or(width)] {
                    text.push(',');
                    text.push_str(v);
                }
                text.push('\n');
            }
        }
        if let Ok(batch) = hermite::io::csv::parse(&text, &defaults(end, knots)) {
            finite_samples(batch)?;
        }
    }

    /// Every accepted random valid spline evaluates (fast f32 path and f64 reference) to
    /// finite samples, with m·S + 1 samples per spline.
    #[test]
    fn valid_splines_evaluate_finite(specs in prop::collection::vec(spec(), 1..6), per in 1..8u32) {
        let dim = specs[0].dim;
        let mut batch = Batch::new(dim).unwrap();
        for s in specs.iter().filter(|s| s.dim == dim) {
            batch.push(&s.points, s.end.clone(), &s.knots).unwrap();
        }
        let curves = solve(batch);
        let samples = hermite::cpu::evaluate(&curves, &Sampling::PerSegment(per), Derivatives::First).unwrap();
        for s in 0..curves.len() {
            prop_assert_eq!(samples.layout.spline(s).len(), curves.segments(s) * per as usize + 1);
        }
        prop_assert!(samples.points.iter().all(|v| v.is_finite()));
        prop_assert!(samples.derivatives.as_ref().unwrap().iter().all(|v| v.is_finite()));
        let reference = hermite::cpu::reference(&curves, &Sampling::PerSegment(per), Derivatives::First).unwrap();
        prop_assert_eq!(&reference.layout, &samples.layout);
        prop_assert!(reference.points.iter().chain(reference.derivatives.as_ref().unwrap()).all(|v| v.is_finite()));
    }
}

fn defaults(end: usize, knots: usize) -> Defaults {
    Defaults {
        end: End::from_name(END_NAMES[end]).unwrap(),
        knots: Knots::from_name(KNOT_NAMES[knots]).unwrap(),
    }
}

/// Solves an accepted batch and checks its samples (f32 path, with derivatives) are finite.
fn finite_samples(batch: Batch) -> Result<(), TestCaseError> {
    let curves = solve(batch);
    prop_assert!(curves.slopes_all_finite(), "non-finite slopes");
    let samples =
        hermite::cpu::evaluate(&curves, &Sampling::PerSegment(3), Derivatives::First).unwrap();
    prop_assert!(
        samples.points.iter().all(|v| v.is_finite()),
        "non-finite sample positions"
    );
    prop_assert!(
        samples.derivatives.unwrap().iter().all(|v| v.is_finite()),
        "non-finite sample derivatives"
    );
    Ok(())
}

trait AllFinite {
    fn slopes_all_finite(&self) -> bool;
}

impl AllFinite for Curves {
    fn slopes_all_finite(&self) -> bool {
        (0..self.len()).all(|s| self.slopes(s).iter().all(|v| v.is_finite()))
    }
}

const JSON_TOKENS: &[&str] = &[
    "{",
    "}",
    "[",
    "]",
    ",",
    ":",
    "\"splines\"",
    "\"points\"",
    "\"end\"",
    "\"knots\"",
    "\"tangents\"",
    "\"start_tangent\"",
    "\"end_tangent\"",
    "\"natural\"",
    "\"clamped\"",
    "\"periodic\"",
    "\"not-a-knot\"",
    "\"catmull-rom\"",
    "\"chordal\"",
    "\"centripetal\"",
    "\"uniform\"",
    "\"bogus\"",
    "0",
    "1",
    "2",
    "-1",
    "0.5",
    "3e2",
    "1e999",
    "-1e999",
    "null",
    "true",
    "\"",
    " ",
    "\n",
];

/// A JSON number: mostly moderate, sometimes zero, repeated, tiny or out of range.
fn number() -> impl Strategy<Value = serde_json::Value> {
    prop_oneof![
        600 => (-1e3..1e3f64).prop_map(serde_json::Value::from),
        200 => prop::sample::select(&[0.0, 1.0, -1.0, 2.0, 1e-300, 1e6, -1e6][..]).prop_map(serde_json::Value::from),
        // One bad number spoils a whole file: keep them rare.
        1 => prop_oneof![Just(serde_json::Value::from("1")), Just(serde_json::Value::Null)],
    ]
}

fn row(dim: std::ops::RangeInclusive<usize>) -> impl Strategy<Value = serde_json::Value> {
    prop::collection::vec(number(), dim).prop_map(serde_json::Value::from)
}

fn rows() -> impl Strategy<Value = serde_json::Value> {
    prop_oneof![8 => 1..=4usize, 1 => 0..=5usize].prop_flat_map(|d| {
        prop_oneof![
            16 => prop::collection::vec(row(d..=d), 0..8),
            1 => prop::collection::vec(row(0..=5), 0..8),
        ]
        .prop_map(serde_json::Value::from)
    })
}

fn json_spline() -> impl Strategy<Value = serde_json::Value> {
    let name = prop::sample::select(
        &[
            "natural",
            "clamped",
            "not-a-knot",
            "periodic",
            "catmull-rom",
            "tangents",
            "uniform",
            "chordal",
            "centripetal",
            "",
            "Natural",
        ][..],
    );
    (
        rows(),
        prop::option::of(name.clone()),
        prop::option::of(row(0..=5)),
        prop::option::of(row(0..=5)),
        prop::option::of(rows()),
        prop::option::of(prop_oneof![
            name.prop_map(serde_json::Value::from),
            prop::collection::vec(number(), 0..10).prop_map(serde_json::Value::from),
            prop::collection::vec(0.1..3.0f64, 1..10).prop_map(|g| {
                let mut x = 0.0;
                serde_json::Value::from(
                    g.iter()
                        .map(|d| {
                            x += d;
                            x
                        })
                        .collect::<Vec<f64>>(),
                )
            }),
        ]),
        prop::option::weighted(0.03, Just(serde_json::Value::from(1))),
    )
        .prop_map(|(points, end, start, stop, tangents, knots, extra)| {
            let mut o = serde_json::Map::new();
            o.insert("points".into(), points);
            if let Some(e) = end {
                o.insert("end".into(), e.into());
            }
            if let Some(v) = start {
                o.insert("start_tangent".into(), v);
            }
            if let Some(v) = stop {
                o.insert("end_tangent".into(), v);
            }
            if let Some(v) = tangents {
                o.insert("tangents".into(), v);
            }
            if let Some(v) = knots {
                o.insert("knots".into(), v);
            }
            if let Some(v) = extra {
                o.insert("color".into(), v);
            }
            serde_json::Value::Object(o)
        })
}

fn json_file() -> impl Strategy<Value = serde_json::Value> {
    prop_oneof![
        40 => prop::collection::vec(json_spline(), 0..5)
            .prop_map(|s| serde_json::json!({ "splines": s })),
        1 => Just(serde_json::json!({})),
        1 => Just(serde_json::json!([])),
        1 => Just(serde_json::json!({ "splines": 3 })),
    ]
}

fn csv_token() -> impl Strategy<Value = String> {
    prop_oneof![
        80 => (-1e3..1e3f64).prop_map(|v| v.to_string()),
        30 => prop::sample::select(&["0", "1", "-1", "2", "1e-300"][..]).prop_map(String::from),
        1 => prop::sample::select(&["nan", "inf", "-inf", "NaN", "x", "", " 1 ", "1e999"][..])
            .prop_map(String::from),
    ]
}

/// Finite inputs too large for the f32 samples (or whose slopes overflow f64) must be
/// refused, or else evaluate to finite samples: an accepted batch never yields NaN or inf.
#[test]
fn huge_finite_values_are_refused_or_evaluate_finite() {
    let inputs = [
        r#"{"splines":[{"points":[[0,0],[1e300,1],[2,2]]}]}"#,
        r#"{"splines":[{"points":[[0],[1e39],[2]], "end":"catmull-rom"}]}"#,
        r#"{"splines":[{"points":[[0,0],[1e30,1],[2,2]], "knots":[0, 1e-10, 1]}]}"#,
    ];
    let mut accepted_non_finite = Vec::new();
    for text in inputs {
        let Ok(batch) = hermite::io::json::parse(text, &Defaults::default()) else {
            continue;
        };
        let curves = solve(batch);
        // Refused after solving (the slopes overflow f32) counts as refused.
        let Ok(samples) =
            hermite::cpu::evaluate(&curves, &Sampling::PerSegment(4), Derivatives::First)
        else {
            continue;
        };
        let bad = samples
            .points
            .iter()
            .chain(samples.derivatives.as_ref().unwrap())
            .filter(|v| !v.is_finite())
            .count();
        if bad > 0 {
            accepted_non_finite.push(format!("{text}: {bad} non-finite sample values"));
        }
    }
    assert!(
        accepted_non_finite.is_empty(),
        "accepted, then sampled to NaN/inf:\n{}",
        accepted_non_finite.join("\n")
    );
}
