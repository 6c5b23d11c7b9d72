//! Criterion benchmark: the arc length of every spline of the benchmark batch (100 000
//! natural 2-D splines × 16 points, solved once beforehand), `Curves::lengths` against
//! kurbo's `arclen` at accuracy 1e-9 on the same Béziers (`Curves::bezier_xy`), both with
//! rayon over splines. Before timing, the two are compared (largest relative difference),
//! and timed in turn seven times each, interleaved (medians and their ratio: the figure
//! that a busy machine's load shifts least), then by criterion.
//! `cargo bench --bench lengths`.

#![expect(
    missing_docs,
    reason = "criterion_main! generates an undocumented main"
)]

use criterion::{Criterion, criterion_group, criterion_main};
use hermite::Curves;
use kurbo::{CubicBez, ParamCurveArclen, Point};
use rayon::prelude::*;
use std::hint::black_box;
use std::time::Instant;

use hermite::testing::random;

const SPLINES: usize = 100_000;
const POINTS: usize = 16;
const ACCURACY: f64 = 1e-9;

fn kurbo_lengths(curves: &Curves) -> Vec<f64> {
    (0..curves.len())
        .into_par_iter()
        .with_min_len(64)
        .map(|s| {
            (0..curves.segments(s))
                .map(|k| {
                    let b = curves.bezier_xy(s, k).map(|p| Point::new(p[0], p[1]));
                    CubicBez::new(b[0], b[1], b[2], b[3]).arclen(ACCURACY)
                })
                .sum()
        })
        .collect()
}

fn lengths(c: &mut Criterion) {
    let curves = hermite::solve(random::uniform(2, SPLINES, POINTS, 1));
    let (ours, theirs) = (curves.lengths(), kurbo_lengths(&curves));
    let worst = ours
        .iter()
        .zip(&theirs)
        .map(|(a, b)| ((a - b) / a).abs())
        .fold(0.0, f64::max);
    eprintln!("largest relative difference, hermite vs kurbo arclen({ACCURACY:e}): {worst:.2e}");
    let (mut ours, mut theirs, mut ratios) = (Vec::new(), Vec::new(), Vec::new());
    for _ in 0..7 {
        let t = Instant::now();
        black_box(curves.lengths());
        let a = t.elapsed().as_secs_f64();
        let t = Instant::now();
        black_box(kurbo_lengths(&curves));
        let b = t.elapsed().as_secs_f64();
        ours.push(a);
        theirs.push(b);
        ratios.push(b / a);
    }
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    eprintln!(
        "interleaved, {} threads: hermite {:.3} s, kurbo {:.3} s (medians of 7), kurbo / hermite {:.2}",
        rayon::current_num_threads(),
        median(&mut ours),
        median(&mut theirs),
        median(&mut ratios)
    );
    let mut g = c.benchmark_group("lengths");
    g.sample_size(10);
    g.bench_function("hermite Curves::lengths, 100k x 16 natural 2d", |b| {
        b.iter(|| black_box(curves.lengths()));
    });
    g.bench_function("kurbo arclen(1e-9), 100k x 16 natural 2d", |b| {
        b.iter(|| black_box(kurbo_lengths(&curves)));
    });
    g.finish();
}

criterion_group!(benches, lengths);
criterion_main!(benches);
