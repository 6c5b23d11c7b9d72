//! Flattening within a tolerance, on the same curves: kurbo's `flatten`, lyon_geom's
//! `for_each_flattened`, and hermite's own placement by curvature
//! (`Sampling::Tolerance`), with the uniform bound `n = ceil(sqrt(max |c''| / (8 T)))`
//! for reference. Wall time, points per segment, output points per second (the slope
//! solve included on every side, rayon over splines on every side, median of interleaved
//! runs), and the largest distance of each polyline from the curve on a sample of
//! splines; at the end, per tolerance, hermite's time over lyon_geom's and its points
//! over kurbo's. lyon_geom's row writes each spline's points into one reused buffer
//! (nothing kept); a second row keeps them, all in one array of f32 pairs, as hermite
//! keeps its samples.
//!
//! `cargo bench --bench flatten`; `FLATTEN_T` (default `1e-2,1e-3,1e-4`: a list, each
//! measured in the same run) and `FLATTEN_SPLINES` (default 100 000) override the
//! tolerances and the batch size.

use hermite::tolerance::Local;
use hermite::{Curves, Derivatives, Sampling};
use rayon::prelude::*;
use std::hint::black_box;
use std::time::Instant;

use hermite::testing::random;

const POINTS: usize = 16;
const RUNS: usize = 5;
/// Splines whose polylines are checked against the curve.
const CHECKED: usize = 1000;
/// Curve points per polyline piece in that check.
const DENSE: usize = 64;

fn env_or<T: std::str::FromStr>(name: &str, default: T) -> T {
    match std::env::var(name) {
        Ok(v) => v
            .trim()
            .parse()
            .unwrap_or_else(|_| panic!("{name}={v} does not parse")),
        Err(_) => default,
    }
}

/// The Bézier control points of segment `k` of spline `s`.
fn bezier(curves: &Curves, s: usize, k: usize) -> [[f64; 2]; 4] {
    let (x, p, m) = (curves.knots(s), curves.points(s), curves.slopes(s));
    let h = x[k + 1] - x[k];
    let at = |i: usize| [p[2 * i], p[2 * i + 1]];
    let (p0, p3) = (at(k), at(k + 1));
    [
        p0,
        [p0[0] + h * m[2 * k] / 3.0, p0[1] + h * m[2 * k + 1] / 3.0],
        [
            p3[0] - h * m[2 * k + 2] / 3.0,
            p3[1] - h * m[2 * k + 3] / 3.0,
        ],
        p3,
    ]
}

fn kurbo_point(p: [f64; 2]) -> kurbo::Point {
    kurbo::Point::new(p[0], p[1])
}

fn lyon_segment(b: [[f64; 2]; 4]) -> lyon_geom::CubicBezierSegment<f64> {
    let p = |q: [f64; 2]| lyon_geom::point(q[0], q[1]);
    lyon_geom::CubicBezierSegment {
        from: p(b[0]),
        ctrl1: p(b[1]),
        ctrl2: p(b[2]),
        to: p(b[3]),
    }
}

/// kurbo: each spline as one path (a move, then one cubic per segment), flattened; the
/// points are written to a reused buffer. Returns the points emitted.
fn kurbo_flatten(curves: &Curves, t: f64) -> usize {
    (0..curves.len())
        .into_par_iter()
        .map_init(Vec::new, |buf: &mut Vec<kurbo::Point>, s| {
            buf.clear();
            let first = bezier(curves, s, 0)[0];
            let path = std::iter::once(kurbo::PathEl::MoveTo(kurbo_point(first))).chain(
                (0..curves.segments(s)).map(|k| {
                    let b = bezier(curves, s, k);
                    kurbo::PathEl::CurveTo(kurbo_point(b[1]), kurbo_point(b[2]), kurbo_point(b[3]))
                }),
            );
            kurbo::flatten(path, t, |el| match el {
                kurbo::PathEl::MoveTo(p) | kurbo::PathEl::LineTo(p) => buf.push(p),
                _ => {}
            });
            black_box(&buf);
            buf.len()
        })
        .sum()
}

/// lyon_geom: each segment flattened; the start of the spline and the end of every line
/// piece are written to a reused buffer. Returns the points emitted.
fn lyon_flatten(curves: &Curves, t: f64) -> usize {
    (0..curves.len())
        .into_par_iter()
        .map_init(Vec::new, |buf: &mut Vec<lyon_geom::Point<f64>>, s| {
            buf.clear();
            for k in 0..curves.segments(s) {
                let c = lyon_segment(bezier(curves, s, k));
                if k == 0 {
                    buf.push(c.from);
                }
                c.for_each_flattened(t, &mut |line: &lyon_geom::LineSegment<f64>| {
                    buf.push(line.to)
                });
            }
            black_box(&buf);
            buf.len()
        })
        .sum()
}

/// lyon_geom, its points kept as hermite keeps its samples: each spline flattened into a
/// vector of its own, then all of them copied into one array of f32 pairs. Returns the
/// points.
fn lyon_flatten_kept(curves: &Curves, t: f64) -> usize {
    let splines: Vec<Vec<[f32; 2]>> = (0..curves.len())
        .into_par_iter()
        .map(|s| {
            let mut points = Vec::new();
            for k in 0..curves.segments(s) {
                let c = lyon_segment(bezier(curves, s, k));
                if k == 0 {
                    points.push([c.from.x as f32, c.from.y as f32]);
                }
                c.for_each_flattened(t, &mut |line: &lyon_geom::LineSegment<f64>| {
                    points.push([line.to.x as f32, line.to.y as f32])
                });
            }
            points
        })
        .collect();
    let total = splines.iter().map(Vec::len).sum();
    let mut all = vec![[0f32; 2]; total];
    let mut rest = &mut all[..];
    let mut pieces = Vec::with_capacity(splines.len());
    for s in &splines {
        let (head, tail) = std::mem::take(&mut rest).split_at_mut(s.len());
        pieces.push((head, s));
        rest = tail;
    }
    pieces
        .into_par_iter()
        .for_each(|(to, from)| to.copy_from_slice(from));
    black_box(&all);
    total
}

/// The uniform bound's count for one segment.
fn uniform_count(local: &Local<2>, t: f64) -> usize {
    let norm = |v: [f64; 2]| v[0].hypot(v[1]);
    let most = norm(local.d2(0.0)).max(norm(local.d2(1.0)));
    ((most / (8.0 * t)).sqrt().ceil() as usize).max(1)
}

/// Distance from `p` to the segment `a b`.
fn to_segment(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    let s = if len2 > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p[0] - a[0] - s * dx).hypot(p[1] - a[1] - s * dy)
}

/// The largest distance from the exact cubic on `[ua, ub]` (local parameter), sampled at
/// [`DENSE`] points, to the chord `a b`.
fn piece_distance(local: &Local<2>, ua: f64, ub: f64, a: [f64; 2], b: [f64; 2]) -> f64 {
    (0..DENSE)
        .map(|j| {
            let u = ua + (ub - ua) * j as f64 / (DENSE - 1) as f64;
            to_segment(local.at(u), a, b)
        })
        .fold(0.0, f64::max)
}

/// The splines checked: [`CHECKED`] spread over the batch.
fn checked(splines: usize) -> Vec<usize> {
    let n = CHECKED.min(splines);
    (0..n).map(|i| i * splines / n).collect()
}

/// The parameter of `p` on `cubic`, searched forward from `from`: the local minima of
/// the distance (a scan, then kurbo's `nearest` on each bracket), and of those the first
/// within `t / 10` of the nearest. A global nearest point would jump to the far branch of
/// a hairpin that passes close by.
fn parameter_after(cubic: &kurbo::CubicBez, p: kurbo::Point, from: f64, t: f64) -> f64 {
    use kurbo::{ParamCurve, ParamCurveNearest};
    const STEPS: usize = 512;
    let at = |j: usize| from + (1.0 - from) * j as f64 / STEPS as f64;
    let d: Vec<f64> = (0..=STEPS).map(|j| cubic.eval(at(j)).distance(p)).collect();
    let minima: Vec<(f64, f64)> = (0..=STEPS)
        .filter(|&j| (j == 0 || d[j] <= d[j - 1]) && (j == STEPS || d[j] <= d[j + 1]))
        .map(|j| {
            let (lo, hi) = (at(j.saturating_sub(1)), at((j + 1).min(STEPS)));
            let near = cubic.subsegment(lo..hi).nearest(p, 1e-12);
            (near.distance_sq.sqrt(), lo + (hi - lo) * near.t)
        })
        .collect();
    let best = minima.iter().map(|m| m.0).fold(f64::INFINITY, f64::min);
    minima
        .iter()
        .find(|m| m.0 <= best + t / 10.0)
        .map_or(from, |m| m.1)
}

/// kurbo's largest distance: each segment flattened alone, each emitted point given the
/// parameter of its curve point (kurbo's points lie on quadratic approximations, not
/// exactly on the cubic) by [`parameter_after`], ends at 0 and 1.
fn kurbo_distance(curves: &Curves, t: f64) -> f64 {
    checked(curves.len())
        .into_par_iter()
        .map(|s| {
            let mut worst = 0f64;
            for k in 0..curves.segments(s) {
                let b = bezier(curves, s, k);
                let cubic = kurbo::CubicBez::new(
                    kurbo_point(b[0]),
                    kurbo_point(b[1]),
                    kurbo_point(b[2]),
                    kurbo_point(b[3]),
                );
                let mut pts = Vec::new();
                kurbo::flatten(
                    [
                        kurbo::PathEl::MoveTo(cubic.p0),
                        kurbo::PathEl::CurveTo(cubic.p1, cubic.p2, cubic.p3),
                    ],
                    t,
                    |el| {
                        if let kurbo::PathEl::MoveTo(p) | kurbo::PathEl::LineTo(p) = el {
                            pts.push(p);
                        }
                    },
                );
                let last = pts.len() - 1;
                let mut u = vec![0.0; last + 1];
                u[last] = 1.0;
                for i in 1..last {
                    u[i] = parameter_after(&cubic, pts[i], u[i - 1], t);
                }
                let local = Local::<2>::of(curves, s, k);
                for i in 0..last {
                    let (a, b) = (pts[i], pts[i + 1]);
                    worst = worst.max(piece_distance(
                        &local,
                        u[i],
                        u[i + 1],
                        [a.x, a.y],
                        [b.x, b.y],
                    ));
                }
            }
            worst
        })
        .reduce(|| 0.0, f64::max)
}

/// lyon_geom's largest distance, with the parameter ranges its flattening reports.
fn lyon_distance(curves: &Curves, t: f64) -> f64 {
    checked(curves.len())
        .into_par_iter()
        .map(|s| {
            let mut worst = 0f64;
            for k in 0..curves.segments(s) {
                let local = Local::<2>::of(curves, s, k);
                let c = lyon_segment(bezier(curves, s, k));
                let (mut with_t, mut plain) = (0, 0);
                c.for_each_flattened(t, &mut |_: &lyon_geom::LineSegment<f64>| plain += 1);
                c.for_each_flattened_with_t(t, &mut |line, range| {
                    with_t += 1;
                    let (a, b) = (line.from, line.to);
                    worst = worst.max(piece_distance(
                        &local,
                        range.start,
                        range.end,
                        [a.x, a.y],
                        [b.x, b.y],
                    ));
                });
                assert_eq!(with_t, plain, "lyon's two flattenings differ");
            }
            worst
        })
        .reduce(|| 0.0, f64::max)
}

/// The uniform bound's largest distance: pieces at `u = j / n`, exact f64 points.
fn uniform_distance(curves: &Curves, t: f64) -> f64 {
    checked(curves.len())
        .into_par_iter()
        .map(|s| {
            let mut worst = 0f64;
            for k in 0..curves.segments(s) {
                let local = Local::<2>::of(curves, s, k);
                let n = uniform_count(&local, t);
                for j in 0..n {
                    let (ua, ub) = (j as f64 / n as f64, (j + 1) as f64 / n as f64);
                    let d = piece_distance(&local, ua, ub, local.at(ua), local.at(ub));
                    worst = worst.max(d);
                }
            }
            worst
        })
        .reduce(|| 0.0, f64::max)
}

/// hermite's largest distance: its own f32 output points as the polyline, the placed
/// parameters for the pieces.
fn hermite_distance(curves: &Curves, samples: &hermite::Samples) -> f64 {
    let layout = &samples.layout;
    let placement = layout.placement.as_ref().expect("placed by tolerance");
    checked(curves.len())
        .into_par_iter()
        .map(|s| {
            let x = curves.knots(s);
            let pts = samples.spline(s);
            let ts = placement.parameters.spline(s);
            let mut worst = 0f64;
            for i in 0..ts.len() - 1 {
                let (k, ti) = layout.parameter(curves, s, i);
                let h = x[k + 1] - x[k];
                let (ua, ub) = ((ti - x[k]) / h, (ts[i + 1] - x[k]) / h);
                let a = [f64::from(pts[2 * i]), f64::from(pts[2 * i + 1])];
                let b = [f64::from(pts[2 * i + 2]), f64::from(pts[2 * i + 3])];
                let local = Local::<2>::of(curves, s, k);
                worst = worst.max(piece_distance(&local, ua, ub, a, b));
            }
            worst
        })
        .reduce(|| 0.0, f64::max)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_string())
        })
        .unwrap_or_else(|| "unknown".into())
}

struct Row {
    method: &'static str,
    points: usize,
    max_distance: f64,
    seconds: Option<f64>,
}

fn main() {
    let tolerances: Vec<f64> = std::env::var("FLATTEN_T")
        .unwrap_or_else(|_| "1e-2,1e-3,1e-4".into())
        .split(',')
        .map(|v| {
            v.trim()
                .parse()
                .unwrap_or_else(|_| panic!("FLATTEN_T: {v} does not parse"))
        })
        .collect();
    let splines: usize = env_or("FLATTEN_SPLINES", 100_000);
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    println!(
        "cpu: {} ({cores} cores, {} rayon threads)",
        cpu_model(),
        rayon::current_num_threads()
    );
    let batch = random::uniform(2, splines, POINTS, 1);
    let curves = hermite::solve(batch.clone());
    let segments = curves.total_segments();
    println!(
        "batch: {splines} natural 2-D splines x {POINTS} points, uniform knots, {segments} \
         segments; median of {RUNS} interleaved runs"
    );
    let per_segment = |points: usize| (points - splines) as f64 / segments as f64;
    let mut summary = Vec::new();
    for &t in &tolerances {
        let rows = measure(&batch, &curves, t);
        println!("tolerance {t:e}");
        println!(
            "{:<26} {:>14} {:>12} {:>14} {:>10}",
            "method", "points/segment", "M points/s", "max distance", "median s"
        );
        for r in &rows {
            let (rate, secs) = match r.seconds {
                Some(s) => (
                    format!("{:.2}", r.points as f64 / s / 1e6),
                    format!("{s:.4}"),
                ),
                None => ("-".into(), "-".into()),
            };
            println!(
                "{:<26} {:>14.3} {:>12} {:>14.3e} {:>10}",
                r.method,
                per_segment(r.points),
                rate,
                r.max_distance,
                secs
            );
        }
        for r in &rows {
            let json = serde_json::json!({
                "method": r.method,
                "tolerance": t,
                "points_per_segment": per_segment(r.points),
                "points_per_s": r.seconds.map(|s| r.points as f64 / s),
                "max_distance": r.max_distance,
                "seconds": r.seconds,
            });
            println!("{json}");
        }
        let [kurbo, lyon, kept, hermite] = [&rows[0], &rows[1], &rows[2], &rows[3]];
        summary.push((
            t,
            hermite.seconds.unwrap() / lyon.seconds.unwrap(),
            hermite.seconds.unwrap() / kept.seconds.unwrap(),
            per_segment(hermite.points) / per_segment(kurbo.points),
        ));
        assert!(
            hermite.max_distance <= t,
            "hermite's polyline is {:e} from the curve, over the tolerance {t:e}",
            hermite.max_distance
        );
    }
    println!(
        "{:<12} {:>22} {:>30} {:>24}",
        "tolerance",
        "hermite s / lyon_geom s",
        "hermite s / lyon_geom kept s",
        "hermite points / kurbo's"
    );
    for (t, time, kept, points) in summary {
        println!("{t:<12e} {time:>22.3} {kept:>30.3} {points:>24.3}");
    }
}

/// Counts, distances and timings of every method at tolerance `t`.
fn measure(batch: &hermite::Batch, curves: &Curves, t: f64) -> [Row; 6] {
    let splines = curves.len();
    let sampling = Sampling::Tolerance(t);

    // Counts and distances, outside the timings.
    let hermite_samples =
        hermite::cpu::evaluate(curves, &sampling, Derivatives::None).expect("evaluates");
    let hermite_points = hermite_samples.len();
    let hermite_max = hermite_distance(curves, &hermite_samples);
    drop(hermite_samples);
    let uniform_points = splines
        + (0..curves.len())
            .into_par_iter()
            .map(|s| {
                (0..curves.segments(s))
                    .map(|k| uniform_count(&Local::<2>::of(curves, s, k), t))
                    .sum::<usize>()
            })
            .sum::<usize>();
    let kurbo_points = kurbo_flatten(curves, t);
    let lyon_points = lyon_flatten(curves, t);
    let (kurbo_max, lyon_max, uniform_max) = (
        kurbo_distance(curves, t),
        lyon_distance(curves, t),
        uniform_distance(curves, t),
    );

    // Timings, interleaved run by run.
    let mut times: [Vec<f64>; 6] = Default::default();
    for _ in 0..RUNS {
        let input = batch.clone();
        let start = Instant::now();
        let c = hermite::solve(input);
        let n = kurbo_flatten(&c, t);
        times[0].push(start.elapsed().as_secs_f64());
        assert_eq!(n, kurbo_points);
        drop(c);

        let input = batch.clone();
        let start = Instant::now();
        let c = hermite::solve(input);
        let n = lyon_flatten(&c, t);
        times[1].push(start.elapsed().as_secs_f64());
        assert_eq!(n, lyon_points);
        drop(c);

        let input = batch.clone();
        let start = Instant::now();
        let c = hermite::solve(input);
        let out = hermite::cpu::evaluate(&c, &sampling, Derivatives::None).expect("evaluates");
        times[2].push(start.elapsed().as_secs_f64());
        assert_eq!(out.len(), hermite_points);
        drop((out, c));

        let start = Instant::now();
        let placed = hermite::tolerance::place(curves, t).expect("places");
        times[3].push(start.elapsed().as_secs_f64());
        assert_eq!(placed.parameters.values().len(), hermite_points);
        drop(placed);

        let input = batch.clone();
        let start = Instant::now();
        let c = hermite::solve(input);
        times[4].push(start.elapsed().as_secs_f64());
        drop(c);

        let input = batch.clone();
        let start = Instant::now();
        let c = hermite::solve(input);
        let n = lyon_flatten_kept(&c, t);
        times[5].push(start.elapsed().as_secs_f64());
        assert_eq!(n, lyon_points);
        drop(c);
    }
    let [kurbo_t, lyon_t, hermite_t, place_t, solve_t, lyon_kept_t] = times.map(median);
    println!("solve alone at {t:e}: {solve_t:.4} s (median)");
    [
        Row {
            method: "kurbo",
            points: kurbo_points,
            max_distance: kurbo_max,
            seconds: Some(kurbo_t),
        },
        Row {
            method: "lyon_geom",
            points: lyon_points,
            max_distance: lyon_max,
            seconds: Some(lyon_t),
        },
        Row {
            method: "lyon_geom, points kept",
            points: lyon_points,
            max_distance: lyon_max,
            seconds: Some(lyon_kept_t),
        },
        Row {
            method: "hermite",
            points: hermite_points,
            max_distance: hermite_max,
            seconds: Some(hermite_t),
        },
        Row {
            method: "hermite place (no solve)",
            points: hermite_points,
            max_distance: hermite_max,
            seconds: Some(place_t),
        },
        Row {
            method: "uniform bound",
            points: uniform_points,
            max_distance: uniform_max,
            seconds: None,
        },
    ]
}
