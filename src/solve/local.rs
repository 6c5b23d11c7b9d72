//! Local slope rules, per coordinate, each slope from a few neighbouring chords: SciPy's
//! `PchipInterpolator` (Fritsch–Carlson with Fritsch–Butland's weighted harmonic mean and
//! SciPy's three-point ends) and `Akima1DInterpolator` (`akima`, `makima`), written as SciPy
//! writes them so that they agree to rounding.

use super::{Gaps, chord};

/// PCHIP: zero at a local extremum or next to a flat chord, else the weighted harmonic
/// mean of the two chords; at the ends, a one-sided three-point estimate kept
/// shape-preserving. Two points make a straight line.
pub(super) fn pchip<const D: usize, G: Gaps>(g: G, p: &[[f64; D]], m: &mut [[f64; D]]) {
    let n = m.len();
    let delta = |k: usize| chord(&p[k], &p[k + 1], g.h(k));
    if n == 2 {
        m[0] = delta(0);
        m[1] = m[0];
        return;
    }
    for (k, mk) in m.iter_mut().enumerate().take(n - 1).skip(1) {
        let (hp, hk) = (g.h(k - 1), g.h(k));
        let (a, b) = (delta(k - 1), delta(k));
        let (w1, w2) = (2.0 * hk + hp, hk + 2.0 * hp);
        *mk = std::array::from_fn(|c| {
            if a[c].signum() != b[c].signum() || a[c] == 0.0 || b[c] == 0.0 {
                0.0
            } else {
                1.0 / ((w1 / a[c] + w2 / b[c]) / (w1 + w2))
            }
        });
    }
    m[0] = edge(g.h(0), g.h(1), delta(0), delta(1));
    m[n - 1] = edge(g.h(n - 2), g.h(n - 3), delta(n - 2), delta(n - 3));
}

/// SciPy's `PchipInterpolator._edge_case`: the three-point estimate, zeroed when it
/// points against the end chord, and limited to three times that chord when the chords
/// change sign.
fn edge<const D: usize>(h0: f64, h1: f64, m0: [f64; D], m1: [f64; D]) -> [f64; D] {
    std::array::from_fn(|c| {
        let d = ((2.0 * h0 + h1) * m0[c] - h0 * m1[c]) / (h0 + h1);
        let sign = |v: f64| if v == 0.0 { 0.0 } else { v.signum() };
        if sign(d) != sign(m0[c]) {
            0.0
        } else if sign(m0[c]) != sign(m1[c]) && d.abs() > 3.0 * m0[c].abs() {
            3.0 * m0[c]
        } else {
            d
        }
    })
}

/// Akima's slopes (`modified` for makima): each a weighted mean of the chords either side,
/// weighted by how much the chords change beyond them (makima adds half their sum's
/// magnitude, which keeps flat runs flat); two chords extrapolated linearly at each end;
/// where both weights vanish, the mean of the chords two away. Two points make a straight
/// line.
pub(super) fn akima<const D: usize, G: Gaps>(
    g: G,
    p: &[[f64; D]],
    m: &mut [[f64; D]],
    modified: bool,
) {
    let n = m.len();
    if n == 2 {
        m[0] = chord(&p[0], &p[1], g.h(0));
        m[1] = m[0];
        return;
    }
    // Chords with two more at each end: s[k + 2] is the chord of segment k.
    let mut s = vec![[0.0; D]; n + 3];
    for k in 0..n - 1 {
        s[k + 2] = chord(&p[k], &p[k + 1], g.h(k));
    }
    let line =
        |a: [f64; D], b: [f64; D]| -> [f64; D] { std::array::from_fn(|c| 2.0 * a[c] - b[c]) };
    s[1] = line(s[2], s[3]);
    s[0] = line(s[1], s[2]);
    s[n + 1] = line(s[n], s[n - 1]);
    s[n + 2] = line(s[n + 1], s[n]);
    let weight = |a: f64, b: f64| {
        let w = (b - a).abs();
        if modified { w + 0.5 * (b + a).abs() } else { w }
    };
    // Weights before and after each node; a node's slope is defined where they do not
    // both vanish, measured against the largest over the spline (as SciPy, over every
    // coordinate).
    let weights = |i: usize, c: usize| {
        (
            weight(s[i + 2][c], s[i + 3][c]),
            weight(s[i][c], s[i + 1][c]),
        )
    };
    let largest = (0..n)
        .flat_map(|i| (0..D).map(move |c| (i, c)))
        .map(|(i, c)| {
            let (f1, f2) = weights(i, c);
            f1 + f2
        })
        .fold(f64::NEG_INFINITY, f64::max);
    for (i, mi) in m.iter_mut().enumerate() {
        *mi = std::array::from_fn(|c| {
            let (f1, f2) = weights(i, c);
            let f12 = f1 + f2;
            if f12 > 1e-9 * largest {
                // The weights as fractions first: a product of a weight and a chord
                // could overflow where the slope does not (SciPy's `test_no_overflow`).
                (f1 / f12) * s[i + 1][c] + (f2 / f12) * s[i + 2][c]
            } else {
                0.5 * (s[i + 3][c] + s[i][c])
            }
        });
    }
}
