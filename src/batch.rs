//! Many splines in flat arrays with offset tables, validated as they are added.

use crate::error::{Error, F32_LIMIT, Problem, Result};
use crate::knots::Knots;

/// The most coordinates a point may have.
pub const MAX_DIM: usize = 4;

/// Evaluates `$body` with `const $d: usize` set to `$dim` (1 to [`MAX_DIM`]), so that the
/// per-point loops inside have lengths known at compile time.
#[macro_export]
#[doc(hidden)]
macro_rules! with_dim {
    ($dim:expr, $d:ident => $body:expr) => {
        match $dim {
            1 => {
                const $d: usize = 1;
                $body
            }
            2 => {
                const $d: usize = 2;
                $body
            }
            3 => {
                const $d: usize = 3;
                $body
            }
            _ => {
                const $d: usize = 4;
                $body
            }
        }
    };
}

/// How a spline's slopes are found (its end condition, in SciPy's names).
#[derive(Debug, Clone, PartialEq, Default)]
pub enum End {
    /// Second derivative zero at both ends (the default).
    #[default]
    Natural,
    /// Given first derivatives (with respect to the knot parameter) at both ends; zero when absent.
    Clamped {
        /// Slope at the first point (the first `dim` entries are used).
        start: [f64; MAX_DIM],
        /// Slope at the last point.
        end: [f64; MAX_DIM],
    },
    /// Third derivative continuous at the second and second-to-last knots (SciPy's default).
    NotAKnot,
    /// A closed curve: n segments, the last joining the last point back to the first.
    Periodic,
    /// No solve: central differences, one-sided at the ends (C1 only).
    CatmullRom,
    /// No solve: the slope at every point is given (`dim` values per point, flat).
    Tangents(Vec<f64>),
}

/// An end condition without its data: what the solve dispatches on, one byte a spline.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    Natural,
    Clamped,
    NotAKnot,
    Periodic,
    CatmullRom,
    Tangents,
}

impl End {
    /// Its [`Kind`].
    pub(crate) fn kind(&self) -> Kind {
        match self {
            End::Natural => Kind::Natural,
            End::Clamped { .. } => Kind::Clamped,
            End::NotAKnot => Kind::NotAKnot,
            End::Periodic => Kind::Periodic,
            End::CatmullRom => Kind::CatmullRom,
            End::Tangents(_) => Kind::Tangents,
        }
    }

    /// The name used in input files (`tangents` for explicit slopes).
    pub fn name(&self) -> &'static str {
        match self {
            End::Natural => "natural",
            End::Clamped { .. } => "clamped",
            End::NotAKnot => "not-a-knot",
            End::Periodic => "periodic",
            End::CatmullRom => "catmull-rom",
            End::Tangents(_) => "tangents",
        }
    }

    /// Parses an `end` name (clamped with zero slopes).
    pub fn from_name(name: &str) -> Result<Self, Problem> {
        Ok(match name {
            "natural" => End::Natural,
            "clamped" => End::Clamped {
                start: [0.0; MAX_DIM],
                end: [0.0; MAX_DIM],
            },
            "not-a-knot" => End::NotAKnot,
            "periodic" => End::Periodic,
            "catmull-rom" => End::CatmullRom,
            _ => return Err(Problem::UnknownEnd(name.to_owned())),
        })
    }

    /// Whether the curve closes on itself (one more node and segment than an open one).
    pub fn is_closed(&self) -> bool {
        matches!(self, End::Periodic)
    }

    /// The fewest points this end condition accepts.
    pub fn min_points(&self) -> usize {
        if self.is_closed() { 3 } else { 2 }
    }
}

/// Many splines of one dimension in flat arrays.
///
/// Spline `s` has points `points[point_offsets[s] * dim .. point_offsets[s + 1] * dim]`
/// and knots `knots[node_offsets[s] .. node_offsets[s + 1]]`: one knot per point, plus
/// one closing the loop for a periodic spline. Every spline in a batch has been validated.
#[derive(Debug, Clone, PartialEq)]
pub struct Batch {
    dim: usize,
    points: Vec<f64>,
    point_offsets: Vec<usize>,
    knots: Vec<f64>,
    node_offsets: Vec<usize>,
    /// Each spline's end condition without its data (the solve's hot loop reads these).
    kinds: Vec<Kind>,
    /// The end conditions that carry data (clamped, explicit tangents), with their splines'
    /// indices in order: the others are whole in `kinds`, and a batch of them holds (and
    /// clones, and drops) no 72-byte `End` per spline.
    data_ends: Vec<(usize, End)>,
    /// Whether each spline has uniform knots (the solve then need not read them).
    uniform: Vec<bool>,
}

/// A batch taken apart for the solve.
pub(crate) struct Parts {
    pub points: Vec<f64>,
    pub knots: Vec<f64>,
    pub node_offsets: Vec<usize>,
    pub kinds: Vec<Kind>,
    pub data_ends: Vec<(usize, End)>,
    pub uniform: Vec<bool>,
}

impl Parts {
    /// The end condition of spline `s`.
    pub fn end(&self, s: usize) -> &End {
        end_of(self.kinds[s], &self.data_ends, s)
    }
}

/// The end condition of spline `s` of kind `kind`, its data looked up when it has some.
fn end_of(kind: Kind, data_ends: &[(usize, End)], s: usize) -> &End {
    match kind {
        Kind::Natural => &End::Natural,
        Kind::NotAKnot => &End::NotAKnot,
        Kind::Periodic => &End::Periodic,
        Kind::CatmullRom => &End::CatmullRom,
        Kind::Clamped | Kind::Tangents => {
            let i = data_ends.partition_point(|(t, _)| *t < s);
            &data_ends[i].1
        }
    }
}

impl Batch {
    /// An empty batch of `dim`-dimensional points (1 to 4).
    pub fn new(dim: usize) -> Result<Self> {
        if !(1..=MAX_DIM).contains(&dim) {
            return Err(Error::Invalid(format!(
                "points have {dim} coordinates; hermite takes 1 to {MAX_DIM}"
            )));
        }
        Ok(Batch {
            dim,
            points: Vec::new(),
            point_offsets: vec![0],
            knots: Vec::new(),
            node_offsets: vec![0],
            kinds: Vec::new(),
            data_ends: Vec::new(),
            uniform: Vec::new(),
        })
    }

    /// Validates one spline and appends it. `points` holds `dim` coordinates per point.
    /// On error the batch is unchanged and the error names the spline's index.
    pub fn push(&mut self, points: &[f64], end: End, knots: &Knots) -> Result<()> {
        let index = self.len();
        self.check(points, &end)
            .and_then(|()| knots.values(points, self.dim, end.is_closed(), &mut self.knots))
            .map_err(|problem| Error::spline(index, problem))?;
        self.points.extend_from_slice(points);
        self.point_offsets.push(self.points.len() / self.dim);
        self.node_offsets.push(self.knots.len());
        self.kinds.push(end.kind());
        if matches!(end, End::Clamped { .. } | End::Tangents(_)) {
            self.data_ends.push((index, end));
        }
        self.uniform.push(*knots == Knots::Uniform);
        Ok(())
    }

    fn check(&self, points: &[f64], end: &End) -> Result<(), Problem> {
        let dim = self.dim;
        if !points.len().is_multiple_of(dim) {
            return Err(Problem::Dimension {
                point: points.len() / dim,
                found: points.len() % dim,
                expected: dim.to_string(),
            });
        }
        let n = points.len() / dim;
        if n < end.min_points() {
            return Err(Problem::TooFewPoints {
                found: n,
                min: end.min_points(),
                end: end.name(),
            });
        }
        finite("point", points, dim)?;
        match end {
            End::Tangents(t) => {
                if t.len() != points.len() {
                    return Err(Problem::TangentCount {
                        found: t.len() / dim,
                        expected: n,
                    });
                }
                finite("tangent", t, dim)
            }
            End::Clamped { start, end } => {
                finite("start_tangent", &start[..dim], dim)?;
                finite("end_tangent", &end[..dim], dim)
            }
            _ => Ok(()),
        }
    }

    /// Coordinates per point.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Number of splines.
    pub fn len(&self) -> usize {
        self.kinds.len()
    }

    /// Whether the batch holds no spline.
    pub fn is_empty(&self) -> bool {
        self.kinds.is_empty()
    }

    /// Total points over all splines.
    pub fn total_points(&self) -> usize {
        self.points.len() / self.dim
    }

    /// The points of spline `s`, `dim` coordinates each.
    pub fn points(&self, s: usize) -> &[f64] {
        &self.points[self.point_offsets[s] * self.dim..self.point_offsets[s + 1] * self.dim]
    }

    /// The knots of spline `s` (points + 1 for a periodic spline).
    pub fn knots(&self, s: usize) -> &[f64] {
        &self.knots[self.node_offsets[s]..self.node_offsets[s + 1]]
    }

    /// The end condition of spline `s`.
    pub fn end(&self, s: usize) -> &End {
        end_of(self.kinds[s], &self.data_ends, s)
    }

    /// Start of each spline's nodes (knots) and the total at the end: `len() + 1` entries.
    pub fn node_offsets(&self) -> &[usize] {
        &self.node_offsets
    }

    /// Takes the flat arrays apart for the solve.
    pub(crate) fn into_parts(self) -> Parts {
        Parts {
            points: self.points,
            knots: self.knots,
            node_offsets: self.node_offsets,
            kinds: self.kinds,
            data_ends: self.data_ends,
            uniform: self.uniform,
        }
    }
}

/// Finds the first non-finite value, or one beyond [`F32_LIMIT`], reporting the index of
/// the point it belongs to.
fn finite(what: &'static str, values: &[f64], dim: usize) -> Result<(), Problem> {
    match values
        .iter()
        .position(|v| v.is_nan() || v.abs() > F32_LIMIT)
    {
        None => Ok(()),
        Some(i) if values[i].is_finite() => Err(Problem::OutOfRange {
            what,
            index: i / dim,
            value: values[i],
        }),
        Some(i) => Err(Problem::NotFinite {
            what,
            index: i / dim,
            value: values[i],
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offsets_and_refusals() {
        let mut b = Batch::new(2).unwrap();
        b.push(&[0.0, 0.0, 1.0, 1.0], End::Natural, &Knots::Uniform)
            .unwrap();
        b.push(
            &[0.0, 0.0, 1.0, 1.0, 2.0, 0.0],
            End::Periodic,
            &Knots::Chordal,
        )
        .unwrap();
        assert_eq!(b.node_offsets(), [0, 2, 6]);
        assert_eq!(b.points(1).len(), 6);
        let e = b.push(&[0.0, 0.0, 1.0, f64::NAN], End::Natural, &Knots::Uniform);
        assert_eq!(
            e.unwrap_err().to_string(),
            "spline 2: point 1 is not finite (NaN)"
        );
        let e = b.push(&[0.0, 0.0, 1.0, 1.0], End::Periodic, &Knots::Uniform);
        assert_eq!(
            e.unwrap_err().to_string(),
            "spline 2: periodic needs at least 3 points, got 2"
        );
        assert_eq!(b.len(), 2);
        assert!(Batch::new(5).is_err());
    }
}
