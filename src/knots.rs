//! Knot spacing: the parameter value `x_i` of each point.

use crate::error::Problem;

/// How the knots `x_0 < x_1 < ...` of a spline are chosen.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Knots {
    /// `x_i = i` (the default).
    #[default]
    Uniform,
    /// Cumulative distance between consecutive points.
    Chordal,
    /// Cumulative square root of the distance between consecutive points.
    Centripetal,
    /// Given values: one per point, or points + 1 for a periodic spline (the last closes the loop).
    Explicit(Vec<f64>),
}

/// Knot gaps smaller than this fraction of the knots' magnitude leave the solve without
/// precision (the slopes divide by the gap): such input is refused.
pub const MIN_RELATIVE_GAP: f64 = 1e-12;

impl Knots {
    /// The name used in input files.
    pub fn name(&self) -> &'static str {
        match self {
            Knots::Uniform => "uniform",
            Knots::Chordal => "chordal",
            Knots::Centripetal => "centripetal",
            Knots::Explicit(_) => "explicit",
        }
    }

    /// Explicit knots from one value per point (`IN.knots.npy`, Python's per-point
    /// `knots`): a closed spline's closing knot, which has no point of its own, follows
    /// its last knot by the mean gap of the others, `x_{n-1} + (x_{n-1} - x_0) / (n - 1)`
    /// (1 for a single point, which the batch refuses anyway).
    pub fn per_point(values: &[f64], closed: bool) -> Self {
        let mut x = values.to_vec();
        if closed && let (Some(&first), Some(&last)) = (values.first(), values.last()) {
            let gaps = values.len().saturating_sub(1).max(1) as f64;
            let gap = if values.len() > 1 {
                (last - first) / gaps
            } else {
                1.0
            };
            x.push(last + gap);
        }
        Knots::Explicit(x)
    }

    /// Parses `uniform`, `chordal` or `centripetal`.
    pub fn from_name(name: &str) -> Result<Self, Problem> {
        match name {
            "uniform" => Ok(Knots::Uniform),
            "chordal" => Ok(Knots::Chordal),
            "centripetal" => Ok(Knots::Centripetal),
            _ => Err(Problem::UnknownKnots(name.to_owned())),
        }
    }

    /// Appends the knot values of one spline to `out`: one per point of `points`
    /// (`dim` coordinates each), plus one closing the loop when `closed`.
    /// Checks that they increase with usable gaps.
    pub fn values(
        &self,
        points: &[f64],
        dim: usize,
        closed: bool,
        out: &mut Vec<f64>,
    ) -> Result<(), Problem> {
        let start = out.len();
        let result = self.append(points, dim, closed, out);
        if result.is_err() {
            out.truncate(start);
        }
        result
    }

    fn append(
        &self,
        points: &[f64],
        dim: usize,
        closed: bool,
        out: &mut Vec<f64>,
    ) -> Result<(), Problem> {
        let n = points.len() / dim;
        let count = n + usize::from(closed);
        let start = out.len();
        match self {
            Knots::Uniform => out.extend((0..count).map(|i| i as f64)),
            Knots::Explicit(x) => {
                if x.len() != count {
                    return Err(Problem::KnotCount {
                        found: x.len(),
                        expected: count,
                    });
                }
                if let Some((index, &value)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                    return Err(Problem::NotFinite {
                        what: "knot",
                        index,
                        value,
                    });
                }
                if let Some(index) = (1..count).find(|&i| x[i] <= x[i - 1]) {
                    return Err(Problem::KnotsNotIncreasing {
                        index,
                        value: x[index],
                        prev_value: x[index - 1],
                    });
                }
                out.extend_from_slice(x);
            }
            Knots::Chordal | Knots::Centripetal => {
                let name = self.name();
                let mut x = 0.0;
                out.push(x);
                for i in 1..count {
                    let (a, b) = (i - 1, i % n);
                    let d2: f64 = (0..dim)
                        .map(|c| {
                            let d = points[b * dim + c] - points[a * dim + c];
                            d * d
                        })
                        .sum();
                    let d = d2.sqrt();
                    if d == 0.0 {
                        return Err(Problem::ZeroChord {
                            index: a,
                            next: b,
                            knots: name,
                        });
                    }
                    x += if matches!(self, Knots::Chordal) {
                        d
                    } else {
                        d.sqrt()
                    };
                    out.push(x);
                }
            }
        }
        let x = &out[start..];
        let span = x[count - 1] - x[0];
        for i in 0..count - 1 {
            let gap = x[i + 1] - x[i];
            let scale = span.max(x[i].abs()).max(x[i + 1].abs());
            if gap <= MIN_RELATIVE_GAP * scale {
                return Err(Problem::KnotsTooClose {
                    index: i,
                    gap,
                    span,
                });
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chordal_and_centripetal() {
        let p = [0.0, 0.0, 3.0, 4.0, 3.0, 13.0];
        let mut x = Vec::new();
        Knots::Chordal.values(&p, 2, false, &mut x).unwrap();
        assert_eq!(x, [0.0, 5.0, 14.0]);
        x.clear();
        Knots::Centripetal.values(&p, 2, true, &mut x).unwrap();
        let close = (9.0f64 + 169.0).sqrt().sqrt();
        assert_eq!(
            x,
            [
                0.0,
                5f64.sqrt(),
                5f64.sqrt() + 3.0,
                5f64.sqrt() + 3.0 + close
            ]
        );
    }

    #[test]
    fn per_point_closing_knot_is_the_mean_gap_on() {
        assert_eq!(
            Knots::per_point(&[0.0, 1.0, 4.0], true),
            Knots::Explicit(vec![0.0, 1.0, 4.0, 6.0])
        );
        assert_eq!(
            Knots::per_point(&[0.0, 1.0, 4.0], false),
            Knots::Explicit(vec![0.0, 1.0, 4.0])
        );
    }

    #[test]
    fn refusals() {
        let p = [0.0, 1.0, 1.0, 2.0];
        let mut x = Vec::new();
        assert!(matches!(
            Knots::Chordal.values(&p, 1, false, &mut x),
            Err(Problem::ZeroChord { index: 1, .. })
        ));
        let e = Knots::Explicit(vec![0.0, 1.0, 1.0, 2.0]).values(&p, 1, false, &mut x);
        assert!(matches!(
            e,
            Err(Problem::KnotsNotIncreasing { index: 2, .. })
        ));
        let e = Knots::Explicit(vec![0.0, 1.0, 1.0 + 1e-14, 2.0]).values(&p, 1, false, &mut x);
        assert!(matches!(e, Err(Problem::KnotsTooClose { index: 1, .. })));
        let e = Knots::Explicit(vec![0.0, 1.0]).values(&p, 1, false, &mut x);
        assert!(matches!(
            e,
            Err(Problem::KnotCount {
                found: 2,
                expected: 4
            })
        ));
        assert!(x.is_empty());
    }
}
