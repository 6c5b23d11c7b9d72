//! `--at` against `--samples` on the GPU: the 100 000 × 16 natural 2-D batch evaluated at 32
//! samples per segment, and at 32 random parameters per segment (sorted per spline, as a
//! caller resampling curves would give them), interleaved run by run; medians of the
//! end-to-end stream into a touched buffer, positions only. `cargo bench --bench at`.

use std::time::{Duration, Instant};

use hermite::gpu::{Gpu, GpuOptions};
use hermite::{ChunkOut, Derivatives, Sampling};
use hermite::{Extrapolate, Parameters};

use hermite::testing::random;

fn main() {
    let gpu = match GpuOptions::from_env().and_then(|o| Gpu::with_options(&o)) {
        Ok(gpu) => gpu,
        Err(e) => return eprintln!("SKIPPED: no GPU ({e})"),
    };
    let curves = hermite::solve(random::uniform(2, 100_000, 16, 1));
    let mut rng = random::Rng::new(5);
    let lists: Vec<Vec<f64>> = (0..curves.len())
        .map(|s| {
            let x = curves.knots(s);
            let mut l: Vec<f64> = (0..32 * curves.segments(s))
                .map(|_| rng.uniform(x[0], x[x.len() - 1]))
                .collect();
            l.sort_by(f64::total_cmp);
            l
        })
        .collect();
    let at = Sampling::at(Parameters::from_lists(&lists).unwrap(), Extrapolate::Extend);
    let uniform = Sampling::per_segment(32);
    let mut out = vec![1f32; 2 * 100_000 * (15 * 32 + 1)];
    let mut run = |sampling: &Sampling| -> (Duration, usize) {
        let mut n = 0;
        let mut copy = |c: &ChunkOut<'_>| {
            let range = 2 * c.samples.start..2 * c.samples.end;
            out[range].copy_from_slice(c.points);
            n = n.max(c.samples.end);
            Ok(())
        };
        let t = Instant::now();
        let timings = gpu
            .stream(&curves, sampling, Derivatives::None, &mut copy)
            .unwrap();
        if std::env::var_os("AT_TIMINGS").is_some() {
            eprintln!("{timings:?}");
        }
        (t.elapsed(), n)
    };
    run(&uniform);
    run(&at);
    let (mut a, mut b) = (Vec::new(), Vec::new());
    let mut counts = (0, 0);
    for _ in 0..7 {
        let (d, n) = run(&uniform);
        a.push(d);
        counts.0 = n;
        let (d, n) = run(&at);
        b.push(d);
        counts.1 = n;
    }
    a.sort();
    b.sort();
    let (ua, ub) = (a[3].as_secs_f64(), b[3].as_secs_f64());
    let (ra, rb) = (counts.0 as f64 / ua / 1e6, counts.1 as f64 / ub / 1e6);
    println!("adapter: {}", gpu.describe());
    println!(
        "--samples 32:             {} samples, {ua:.3} s, {ra:.0} M samples/s",
        counts.0
    );
    println!(
        "--at, 32 per segment:     {} samples, {ub:.3} s, {rb:.0} M samples/s ({:.0} % of --samples)",
        counts.1,
        100.0 * rb / ra
    );
}
