//! The cubic Hermite bases, their derivatives, and the Bézier form of a segment.
//!
//! A segment from `p0` to `p1` with end slopes `d0`, `d1` (already scaled by the
//! segment's knot spacing `h`) is
//! `p(u) = H0(u) p0 + H1(u) d0 + H2(u) d1 + H3(u) p1` for `u` in `[0, 1]`.

/// The four bases `[H0, H1, H2, H3]` at `u`:
/// `H0 = 1 - 3u² + 2u³`, `H1 = u - 2u² + u³`, `H2 = -u² + u³`, `H3 = 3u² - 2u³`.
#[inline]
pub fn bases(u: f64) -> [f64; 4] {
    let u2 = u * u;
    let u3 = u2 * u;
    [
        1.0 - 3.0 * u2 + 2.0 * u3,
        u - 2.0 * u2 + u3,
        -u2 + u3,
        3.0 * u2 - 2.0 * u3,
    ]
}

/// First derivatives with respect to `u`:
/// `H0' = -6u + 6u²`, `H1' = 1 - 4u + 3u²`, `H2' = -2u + 3u²`, `H3' = 6u - 6u²`.
#[inline]
pub fn bases_d1(u: f64) -> [f64; 4] {
    let u2 = u * u;
    [
        -6.0 * u + 6.0 * u2,
        1.0 - 4.0 * u + 3.0 * u2,
        -2.0 * u + 3.0 * u2,
        6.0 * u - 6.0 * u2,
    ]
}

/// Second derivatives with respect to `u`:
/// `H0'' = -6 + 12u`, `H1'' = -4 + 6u`, `H2'' = -2 + 6u`, `H3'' = 6 - 12u`.
#[inline]
pub fn bases_d2(u: f64) -> [f64; 4] {
    [
        -6.0 + 12.0 * u,
        -4.0 + 6.0 * u,
        -2.0 + 6.0 * u,
        6.0 - 12.0 * u,
    ]
}

/// `w[0] a + w[1] b + w[2] c + w[3] d`, one coordinate.
#[inline]
pub fn combine(w: [f64; 4], a: f64, b: f64, c: f64, d: f64) -> f64 {
    w[0] * a + w[1] * b + w[2] * c + w[3] * d
}

/// The Bézier control points of one coordinate of a Hermite segment:
/// `b0 = p0`, `b1 = p0 + d0/3`, `b2 = p1 - d1/3`, `b3 = p1` (`d0`, `d1` scaled by `h`).
#[inline]
pub fn bezier(p0: f64, d0: f64, d1: f64, p1: f64) -> [f64; 4] {
    [p0, p0 + d0 / 3.0, p1 - d1 / 3.0, p1]
}

/// The bases, their first and their second derivatives at the `S + 1` parameters
/// `u = j / S`, `j = 0..=S`, in f32 (a row: H0..H3, H0'..H3', H0''..H3''): one table serves
/// every segment of a batch (the CPU fast path and the GPU kernel read the same table).
pub fn table(samples_per_segment: u32) -> Vec<[f32; 12]> {
    (0..=samples_per_segment)
        .map(|j| {
            let u = f64::from(j) / f64::from(samples_per_segment);
            let (h, d, dd) = (bases(u), bases_d1(u), bases_d2(u));
            std::array::from_fn(|i| [h, d, dd][i / 4][i % 4] as f32)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bases reproduce the end values and slopes they are named for.
    #[test]
    fn end_values() {
        assert_eq!(bases(0.0), [1.0, 0.0, 0.0, 0.0]);
        assert_eq!(bases(1.0), [0.0, 0.0, 0.0, 1.0]);
        assert_eq!(bases_d1(0.0), [0.0, 1.0, 0.0, 0.0]);
        assert_eq!(bases_d1(1.0), [0.0, 0.0, 1.0, 0.0]);
    }

    /// Derivatives agree with central finite differences.
    #[test]
    fn derivatives_match_finite_differences() {
        let e = 1e-6;
        for k in 0..=10 {
            let u = f64::from(k) / 10.0;
            let (a, b) = (bases(u + e), bases(u - e));
            let (da, db) = (bases_d1(u + e), bases_d1(u - e));
            for i in 0..4 {
                assert!(((a[i] - b[i]) / (2.0 * e) - bases_d1(u)[i]).abs() < 1e-8);
                assert!(((da[i] - db[i]) / (2.0 * e) - bases_d2(u)[i]).abs() < 1e-7);
            }
        }
    }

    /// The Hermite and Bézier forms are the same cubic.
    #[test]
    fn bezier_form_agrees() {
        let (p0, d0, d1, p1) = (0.3, -1.7, 2.5, 4.0);
        let b = bezier(p0, d0, d1, p1);
        for k in 0..=8 {
            let u = f64::from(k) / 8.0;
            let v = 1.0 - u;
            let bez = v * v * v * b[0]
                + 3.0 * v * v * u * b[1]
                + 3.0 * v * u * u * b[2]
                + u * u * u * b[3];
            assert!((bez - combine(bases(u), p0, d0, d1, p1)).abs() < 1e-14);
        }
    }
}
