//! Reproducible random batches for `hermite check`, `bench` and `demo`, the test suites and
//! the benchmarks (no dependency: SplitMix64 is enough for test data).

use hermite::{Batch, End, Knots, MAX_DIM, Side};

/// SplitMix64: a small, fast, well-mixed generator.
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Self {
        Rng(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform integer in `lo..=hi`.
    pub fn int(&mut self, lo: usize, hi: usize) -> usize {
        lo + (self.next_u64() % (hi - lo + 1) as u64) as usize
    }
}

/// The end conditions `mixed` cycles through and `push` picks from.
pub const ENDS: [&str; 6] = [
    "natural",
    "clamped",
    "not-a-knot",
    "periodic",
    "catmull-rom",
    "tangents",
];

/// The knot spacings `mixed` cycles through and `push` picks from.
pub const KNOTS: [&str; 4] = ["uniform", "chordal", "centripetal", "explicit"];

/// The end condition and knot spacing of spline `i` of a [`mixed`] or [`mixed_unit`]
/// batch, as indices into [`ENDS`] and [`KNOTS`].
pub fn mixed_kind(i: usize) -> (usize, usize) {
    (i % ENDS.len(), (i / ENDS.len()) % KNOTS.len())
}

/// A batch covering every end condition × knot spacing, lengths 2 to 64 points and
/// magnitudes from 1e-3 to 1e4 (spline `i` takes end `i % 6` and spacing `(i / 6) % 4`,
/// as [`mixed_kind`] names them).
pub fn mixed(dim: usize, splines: usize, seed: u64) -> Batch {
    let mut rng = Rng::new(seed);
    let mut batch = Batch::new(dim).expect("dim 1 to 4");
    for i in 0..splines {
        let scale = 10f64.powf(rng.uniform(-3.0, 4.0));
        let (end, knots) = mixed_kind(i);
        let n = rng.int(if ENDS[end] == "periodic" { 3 } else { 2 }, 64);
        push(&mut batch, &mut rng, n, end, knots, scale);
    }
    batch
}

/// As [`mixed`], every spline of magnitude 1 (coordinates and slopes within a few units):
/// the batch a tolerance in absolute units means the same for.
pub fn mixed_unit(dim: usize, splines: usize, seed: u64) -> Batch {
    let mut rng = Rng::new(seed);
    let mut batch = Batch::new(dim).expect("dim 1 to 4");
    for i in 0..splines {
        let (end, knots) = mixed_kind(i);
        let n = rng.int(if ENDS[end] == "periodic" { 3 } else { 2 }, 20);
        push(&mut batch, &mut rng, n, end, knots, 1.0);
    }
    batch
}

/// Appends one random valid spline of `n` points to `batch` (at least 3 for periodic):
/// coordinates of magnitude `scale` around a random offset, end condition `ENDS[end % 6]`
/// (natural, clamped, not-a-knot, periodic, catmull-rom, tangents; random slopes for
/// clamped and tangents), knot spacing `knots % 4` (uniform, chordal, centripetal,
/// explicit; [`KNOTS`]).
pub fn push(batch: &mut Batch, rng: &mut Rng, n: usize, end: usize, knots: usize, scale: f64) {
    let dim = batch.dim();
    let offset: [f64; MAX_DIM] = std::array::from_fn(|_| rng.uniform(-2.0, 2.0) * scale);
    let mut points = Vec::with_capacity(n * dim);
    for _ in 0..n {
        points.extend((0..dim).map(|c| offset[c] + rng.uniform(-1.0, 1.0) * scale));
    }
    let mut vector =
        || -> [f64; MAX_DIM] { std::array::from_fn(|_| rng.uniform(-1.0, 1.0) * scale) };
    let end = match ENDS[end % ENDS.len()] {
        "clamped" => End::Clamped {
            start: vector(),
            end: vector(),
        },
        "tangents" => End::Tangents(
            (0..n)
                .flat_map(|_| vector().into_iter().take(dim))
                .collect(),
        ),
        other => End::from_name(other).expect("known end"),
    };
    let knots = match knots % 4 {
        0 => Knots::Uniform,
        1 => Knots::Chordal,
        2 => Knots::Centripetal,
        _ => explicit_knots(rng, n + usize::from(end.is_closed())),
    };
    batch
        .push(&points, end, &knots)
        .expect("generated splines are valid");
}

/// `count` increasing knots from a random start, gaps from 0.25 to 2.
fn explicit_knots(rng: &mut Rng, count: usize) -> Knots {
    let mut x = rng.uniform(-10.0, 10.0);
    Knots::Explicit(
        (0..count)
            .map(|_| {
                x += rng.uniform(0.25, 2.0);
                x
            })
            .collect(),
    )
}

/// The rules [`rules`] cycles through.
pub const RULES: [&str; 4] = ["pair", "pchip", "akima", "makima"];

/// The slope rule and knot spacing of spline `i` of a [`rules`] batch. Flat splines (every
/// third) repeat points, which have no chord length: they take uniform knots for chordal
/// and centripetal.
pub fn rules_kind(i: usize) -> (&'static str, &'static str) {
    let spacing = match ((i / 4) % 4, i.is_multiple_of(3)) {
        (1 | 2, true) => "uniform",
        (k, _) => KNOTS[k],
    };
    (RULES[i % 4], spacing)
}

/// A batch of the other slope rules: spline `i` takes a random `[START, END]` pair (of
/// natural, not-a-knot, first and second derivatives), `pchip`, `akima` or `makima` as
/// `i % 4`, and spacing `(i / 4) % 4`; 2 to 40 points, a third of them with runs of
/// repeated coordinates (flat runs, steps).
pub fn rules(dim: usize, splines: usize, seed: u64) -> Batch {
    assert_eq!(RULES.len(), 4);
    let mut rng = Rng::new(seed);
    let mut batch = Batch::new(dim).expect("dim 1 to 4");
    for i in 0..splines {
        let scale = 10f64.powf(rng.uniform(-2.0, 3.0));
        let n = rng.int(2, 40);
        let (_, spacing) = rules_kind(i);
        let flat = i.is_multiple_of(3);
        let mut points = Vec::with_capacity(n * dim);
        for j in 0..n {
            for c in 0..dim {
                let v = if flat {
                    ((j / 3) as f64 + c as f64).sin().round() * scale
                } else {
                    rng.uniform(-1.0, 1.0) * scale
                };
                points.push(v);
            }
        }
        let side = |rng: &mut Rng| match rng.int(0, 3) {
            0 => Side::Natural,
            1 => Side::NotAKnot,
            2 => Side::First((0..dim).map(|_| rng.uniform(-1.0, 1.0) * scale).collect()),
            _ => Side::Second((0..dim).map(|_| rng.uniform(-1.0, 1.0) * scale).collect()),
        };
        let end = match i % 4 {
            0 => End::Pair {
                start: side(&mut rng),
                end: side(&mut rng),
            },
            1 => End::Pchip,
            2 => End::Akima,
            _ => End::Makima,
        };
        let knots = match spacing {
            "chordal" => Knots::Chordal,
            "centripetal" => Knots::Centripetal,
            "uniform" => Knots::Uniform,
            _ => explicit_knots(&mut rng, n),
        };
        batch
            .push(&points, end, &knots)
            .expect("generated splines are valid");
    }
    batch
}

/// `splines` natural splines of `points` random points each with uniform knots: the
/// benchmark's batch.
pub fn uniform(dim: usize, splines: usize, points: usize, seed: u64) -> Batch {
    let mut rng = Rng::new(seed);
    let mut batch = Batch::new(dim).expect("dim 1 to 4");
    let mut p = vec![0.0; points * dim];
    for _ in 0..splines {
        p.iter_mut().for_each(|v| *v = rng.uniform(-1.0, 1.0));
        batch
            .push(&p, End::Natural, &Knots::Uniform)
            .expect("generated splines are valid");
    }
    batch
}
