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
    /// One condition per end, as SciPy's `bc_type=(start, end)`.
    Pair {
        /// The condition at the first point.
        start: Side,
        /// The condition at the last point.
        end: Side,
    },
    /// Shape-preserving local slopes, per coordinate (SciPy's `PchipInterpolator`): no
    /// overshoot on monotone data, zero slope at local extrema.
    Pchip,
    /// Akima's local slopes, per coordinate (SciPy's `Akima1DInterpolator`).
    Akima,
    /// Modified Akima slopes, per coordinate (`Akima1DInterpolator(method="makima")`): no
    /// overshoot on flat runs and steps.
    Makima,
}

/// One end's row of the tridiagonal solve, its values borrowed (at least `dim` of them).
#[derive(Debug, Clone, Copy)]
pub(crate) enum Row<'a> {
    Natural,
    NotAKnot,
    First(&'a [f64]),
    Second(&'a [f64]),
}

/// The condition at one end of an [`End::Pair`], in SciPy's `bc_type` terms.
#[derive(Debug, Clone, PartialEq)]
pub enum Side {
    /// Second derivative zero.
    Natural,
    /// Third derivative continuous at the next knot in.
    NotAKnot,
    /// The first derivative there (`dim` values), as SciPy's `(1, value)`.
    First(Vec<f64>),
    /// The second derivative there (`dim` values), as SciPy's `(2, value)`.
    Second(Vec<f64>),
}

impl Side {
    /// Parses `"natural"`, `"not-a-knot"`, `{"first": [...]}` or `{"second": [...]}`.
    pub fn from_json(v: &serde_json::Value) -> Result<Self, Problem> {
        use serde_json::Value;
        let numbers =
            |v: &Value| -> Option<Vec<f64>> { v.as_array()?.iter().map(Value::as_f64).collect() };
        match v {
            Value::String(n) if n == "natural" => Ok(Side::Natural),
            Value::String(n) if n == "not-a-knot" => Ok(Side::NotAKnot),
            Value::Object(o) if o.len() == 1 => {
                let (key, value) = o.iter().next().expect("one entry");
                let values = numbers(value).ok_or_else(|| {
                    Problem::Conflict(format!(
                        "end condition {{\"{key}\": ...}} needs an array of numbers"
                    ))
                })?;
                match key.as_str() {
                    "first" => Ok(Side::First(values)),
                    "second" => Ok(Side::Second(values)),
                    _ => Err(Problem::UnknownEnd(v.to_string())),
                }
            }
            _ => Err(Problem::UnknownEnd(v.to_string())),
        }
    }

    pub(crate) fn code(&self) -> u8 {
        match self {
            Side::Natural => 0,
            Side::First(_) => 1,
            Side::Second(_) => 2,
            Side::NotAKnot => 3,
        }
    }

    pub(crate) fn values(&self) -> Option<&[f64]> {
        match self {
            Side::First(v) | Side::Second(v) => Some(v),
            _ => None,
        }
    }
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
    Pair,
    Pchip,
    Akima,
    Makima,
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
            End::Pair { .. } => Kind::Pair,
            End::Pchip => Kind::Pchip,
            End::Akima => Kind::Akima,
            End::Makima => Kind::Makima,
        }
    }

    /// Whether the end condition carries data (kept beside the batch's kinds).
    fn has_data(&self) -> bool {
        matches!(
            self,
            End::Clamped { .. } | End::Tangents(_) | End::Pair { .. }
        )
    }

    /// The conditions at the two ends of a tridiagonal solve (natural, clamped, not-a-knot
    /// and pairs), borrowing their values.
    pub(crate) fn rows(&self) -> Option<(Row<'_>, Row<'_>)> {
        fn side(s: &Side) -> Row<'_> {
            match s {
                Side::Natural => Row::Natural,
                Side::NotAKnot => Row::NotAKnot,
                Side::First(v) => Row::First(v),
                Side::Second(v) => Row::Second(v),
            }
        }
        match self {
            End::Natural => Some((Row::Natural, Row::Natural)),
            End::NotAKnot => Some((Row::NotAKnot, Row::NotAKnot)),
            End::Clamped { start, end } => Some((Row::First(start), Row::First(end))),
            End::Pair { start, end } => Some((side(start), side(end))),
            _ => None,
        }
    }

    /// Parses `--end`'s text: a name, or a JSON `[START, END]` pair
    /// (`'["natural", {"first": [1, 0]}]'`).
    pub fn parse(text: &str) -> Result<Self, Problem> {
        if text.trim_start().starts_with('[') {
            let v: serde_json::Value = serde_json::from_str(text)
                .map_err(|e| Problem::Conflict(format!("end pair {text:?}: {e}")))?;
            End::from_json(&v)
        } else {
            End::from_name(text)
        }
    }

    /// Parses an `end` from JSON: a name, or a `[START, END]` pair of [`Side`]s.
    pub fn from_json(v: &serde_json::Value) -> Result<Self, Problem> {
        match v {
            serde_json::Value::String(name) => End::from_name(name),
            serde_json::Value::Array(pair) if pair.len() == 2 => Ok(End::Pair {
                start: Side::from_json(&pair[0])?,
                end: Side::from_json(&pair[1])?,
            }),
            serde_json::Value::Array(pair) => Err(Problem::Conflict(format!(
                "an end pair is [START, END], not {} condition{}",
                pair.len(),
                if pair.len() == 1 { "" } else { "s" }
            ))),
            other => Err(Problem::UnknownEnd(other.to_string())),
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
            End::Pair { .. } => "pair",
            End::Pchip => "pchip",
            End::Akima => "akima",
            End::Makima => "makima",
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
            "pchip" => End::Pchip,
            "akima" => End::Akima,
            "makima" => End::Makima,
            _ => return Err(Problem::UnknownEnd(name.to_owned())),
        })
    }

    /// Whether the curve closes on itself (one more node and segment than an open one).
    pub fn is_closed(&self) -> bool {
        matches!(self, End::Periodic)
    }

    /// The fewest points this end condition accepts: 2 (for periodic, 2 distinct points
    /// and the closing segment back, as SciPy's 3 points with the last equal to the first).
    pub fn min_points(&self) -> usize {
        2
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
        Kind::Pchip => &End::Pchip,
        Kind::Akima => &End::Akima,
        Kind::Makima => &End::Makima,
        Kind::Clamped | Kind::Tangents | Kind::Pair => {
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

    /// Makes room for `splines` more splines of `points` more points in all, so that pushing
    /// a batch whose size is known grows each array once instead of doubling it.
    pub fn reserve(&mut self, splines: usize, points: usize) {
        self.points.reserve(points * self.dim);
        self.point_offsets.reserve(splines);
        // A periodic spline's closing knot is one more than its points.
        self.knots.reserve(points + splines);
        self.node_offsets.reserve(splines);
        self.kinds.reserve(splines);
        self.uniform.reserve(splines);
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
        if end.has_data() {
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
            End::Pair { start, end } => {
                for (at_start, side) in [(true, start), (false, end)] {
                    if let Some(v) = side.values() {
                        let what = match (side.code(), at_start) {
                            (1, true) => "first derivative at the start",
                            (1, false) => "first derivative at the end",
                            (_, true) => "second derivative at the start",
                            (_, false) => "second derivative at the end",
                        };
                        if v.len() != dim {
                            return Err(Problem::Conflict(format!(
                                "the {what} has {} coordinates, expected {dim}",
                                v.len()
                            )));
                        }
                        finite(what, v, dim)?;
                    }
                }
                Ok(())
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

/// Finds the first non-finite value, reporting the index of the point (or row of `dim`
/// values) it belongs to. Finite values beyond [`F32_LIMIT`] are the f64 reference's to
/// handle; the f32 evaluators refuse them ([`beyond_f32`], `Curves::check_f32`).
pub(crate) fn finite(what: &'static str, values: &[f64], dim: usize) -> Result<(), Problem> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(Problem::NotFinite {
            what,
            index: i / dim,
            value: values[i],
        }),
    }
}

/// The first row of `dim` values with one beyond [`F32_LIMIT`], and that value: samples
/// computed in f32 would overflow there.
pub(crate) fn beyond_f32(values: &[f64], dim: usize) -> Option<(usize, f64)> {
    let i = values.iter().position(|v| v.abs() > F32_LIMIT)?;
    Some((i / dim, values[i]))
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
        let e = b.push(&[0.0, 0.0], End::Periodic, &Knots::Uniform);
        assert_eq!(
            e.unwrap_err().to_string(),
            "spline 2: periodic needs at least 2 points, got 1"
        );
        assert_eq!(b.len(), 2);
        assert!(Batch::new(5).is_err());
    }
}
