//! Criterion benchmark: the arc length of every spline of the benchmark batch (100 000
//! natural 2-D splines × 16 points, solved once beforehand), `Curves::lengths` against
//! kurbo's `arclen` on the same Béziers (`Curves::bezier_xy`), both with rayon over
//! splines: kurbo at accuracy 1e-9 and at 1e-12 (the accuracy `Curves::lengths` keeps).
//! Before timing, they are compared (largest relative difference), and timed in turn seven
//! times each, interleaved (medians and their ratios: the figures that a busy machine's
//! load shifts least), then by criterion.
//! `cargo bench --bench lengths` (`LENGTHS_SPLINES=N` for a smaller batch).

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

/// The batch's splines unless `LENGTHS_SPLINES` says otherwise.
const SPLINES: usize = 100_000;
const POINTS: usize = 16;
const ACCURACY: f64 = 1e-9;
/// `Curves::lengths`' own accuracy, relative.
const OURS: f64 = 1e-12;
/// kurbo's accuracies, each compared and timed.
const KURBO: [f64; 2] = [ACCURACY, OURS];

fn kurbo_lengths(curves: &Curves, accuracy: f64) -> Vec<f64> {
    (0..curves.len())
        .into_par_iter()
        .with_min_len(64)
        .map(|s| {
            (0..curves.segments(s))
                .map(|k| {
                    let b = curves.bezier_xy(s, k).map(|p| Point::new(p[0], p[1]));
                    CubicBez::new(b[0], b[1], b[2], b[3]).arclen(accuracy)
                })
                .sum()
        })
        .collect()
}

fn lengths(c: &mut Criterion) {
    let splines = std::env::var("LENGTHS_SPLINES").map_or(SPLINES, |v| {
        v.trim()
            .parse()
            .unwrap_or_else(|_| panic!("LENGTHS_SPLINES={v} does not parse"))
    });
    let curves = hermite::solve(random::uniform(2, splines, POINTS, 1));
    let ours = curves.lengths();
    for accuracy in KURBO {
        let worst = ours
            .iter()
            .zip(&kurbo_lengths(&curves, accuracy))
            .map(|(a, b)| ((a - b) / a).abs())
            .fold(0.0, f64::max);
        eprintln!(
            "largest relative difference, hermite vs kurbo arclen({accuracy:e}): {worst:.2e}"
        );
    }
    // Per run: hermite's time, then kurbo's at each accuracy.
    let mut times: [Vec<f64>; 3] = Default::default();
    let mut ratios: [Vec<f64>; 2] = Default::default();
    for _ in 0..7 {
        let t = Instant::now();
        black_box(curves.lengths());
        let ours = t.elapsed().as_secs_f64();
        times[0].push(ours);
        for (i, accuracy) in KURBO.into_iter().enumerate() {
            let t = Instant::now();
            black_box(kurbo_lengths(&curves, accuracy));
            let theirs = t.elapsed().as_secs_f64();
            times[1 + i].push(theirs);
            ratios[i].push(theirs / ours);
        }
    }
    let median = |mut v: Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let [ours, at_issue, at_ours] = times.map(median);
    let [ratio_issue, ratio_ours] = ratios.map(median);
    eprintln!(
        "interleaved, {} threads, medians of 7: hermite {ours:.3} s; kurbo arclen({ACCURACY:e}) \
         {at_issue:.3} s, kurbo / hermite {ratio_issue:.2}; kurbo arclen({OURS:e}) \
         {at_ours:.3} s, kurbo / hermite {ratio_ours:.2}",
        rayon::current_num_threads(),
    );
    let mut g = c.benchmark_group("lengths");
    g.sample_size(10);
    g.bench_function("hermite Curves::lengths, 100k x 16 natural 2d", |b| {
        b.iter(|| black_box(curves.lengths()));
    });
    g.bench_function("kurbo arclen(1e-9), 100k x 16 natural 2d", |b| {
        b.iter(|| black_box(kurbo_lengths(&curves, ACCURACY)));
    });
    g.finish();
}

criterion_group!(benches, lengths);
criterion_main!(benches);
