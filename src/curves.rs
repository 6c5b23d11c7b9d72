//! Solved curves: knots, points and slopes at every node — the control data every
//! evaluator reads.

use crate::basis::{bases, bases_d1, bases_d2, bezier, combine};
use crate::batch::MAX_DIM;
use crate::error::{Error, Problem, Result};

/// The solved batch. Spline `s` has nodes `node_offsets[s]..node_offsets[s + 1]`; node `i`
/// has knot `knots[i]`, point `points[i * dim..][..dim]` and slope (derivative with respect
/// to the knot parameter) `slopes[i * dim..][..dim]`. Segment `k` of a spline joins its
/// nodes `k` and `k + 1`; a periodic spline repeats its first point as a last node, so
/// every spline of `n` nodes has `n - 1` segments and every evaluator treats all alike.
#[derive(Debug, Clone, PartialEq)]
pub struct Curves {
    pub(crate) dim: usize,
    pub(crate) node_offsets: Vec<usize>,
    pub(crate) knots: Vec<f64>,
    pub(crate) points: Vec<f64>,
    pub(crate) slopes: Vec<f64>,
    pub(crate) closed: Vec<bool>,
    /// The first (spline, node, value) whose slope the f32 evaluators cannot represent.
    pub(crate) out_of_range: Option<(usize, usize, f64)>,
    /// The first (spline, point, value) beyond the f32 range (the f64 reference takes it).
    pub(crate) point_out_of_range: Option<(usize, usize, f64)>,
}

/// A spline's value and derivatives at one parameter (the first `dim` entries are used).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Evaluation {
    /// Position.
    pub value: [f64; MAX_DIM],
    /// First derivative with respect to the knot parameter.
    pub d1: [f64; MAX_DIM],
    /// Second derivative with respect to the knot parameter.
    pub d2: [f64; MAX_DIM],
}

impl Curves {
    /// Refuses curves whose points, slopes (or slopes times knot gaps) overflow f32: the
    /// f64 reference handles them, the f32 evaluators (GPU and fast CPU) call this first.
    pub fn check_f32(&self) -> Result<()> {
        if let Some((spline, point, value)) = self.point_out_of_range {
            return Err(Error::spline(
                spline,
                Problem::OutOfRange {
                    what: "point",
                    index: point,
                    value,
                },
            ));
        }
        match self.out_of_range {
            None => Ok(()),
            Some((spline, node, value)) => Err(Error::spline(
                spline,
                Problem::OutOfRange {
                    what: "the solved slope at point",
                    index: node,
                    value,
                },
            )),
        }
    }

    /// Gives up the curves, keeping the memory of the slopes for [`crate::solve::solve_reusing`].
    pub fn into_spare(self) -> Vec<f64> {
        self.slopes
    }

    /// Coordinates per point.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Number of splines.
    pub fn len(&self) -> usize {
        self.closed.len()
    }

    /// Whether there is no spline.
    pub fn is_empty(&self) -> bool {
        self.closed.is_empty()
    }

    /// Start of each spline's nodes, and the total node count at the end.
    pub fn node_offsets(&self) -> &[usize] {
        &self.node_offsets
    }

    /// Knots of spline `s`, one per node.
    pub fn knots(&self, s: usize) -> &[f64] {
        &self.knots[self.node_offsets[s]..self.node_offsets[s + 1]]
    }

    /// Points of spline `s`, one per node (a periodic spline ends with its first point again).
    pub fn points(&self, s: usize) -> &[f64] {
        &self.points[self.node_offsets[s] * self.dim..self.node_offsets[s + 1] * self.dim]
    }

    /// Slopes of spline `s`, one per node.
    pub fn slopes(&self, s: usize) -> &[f64] {
        &self.slopes[self.node_offsets[s] * self.dim..self.node_offsets[s + 1] * self.dim]
    }

    /// Whether spline `s` is a closed (periodic) curve.
    pub fn is_closed(&self, s: usize) -> bool {
        self.closed[s]
    }

    /// Segments of spline `s`.
    pub fn segments(&self, s: usize) -> usize {
        self.node_offsets[s + 1] - self.node_offsets[s] - 1
    }

    /// Segments over all splines.
    pub fn total_segments(&self) -> usize {
        self.knots.len() - self.len()
    }

    /// The drawn Bézier control points of segment `k` of spline `s` (DESIGN §1:
    /// b1 = P_k + h_k m_k / 3, b2 = P_{k+1} − h_k m_{k+1} / 3): x and y for dims 2 to 4,
    /// and for dim 1 the graph (t, x), whose t is exactly linear in the segment's parameter.
    pub fn bezier_xy(&self, s: usize, k: usize) -> [[f64; 2]; 4] {
        let (x, p, m, d) = (self.knots(s), self.points(s), self.slopes(s), self.dim);
        let h = x[k + 1] - x[k];
        let axis = |c: usize| {
            bezier(
                p[k * d + c],
                h * m[k * d + c],
                h * m[(k + 1) * d + c],
                p[(k + 1) * d + c],
            )
        };
        let (bx, by) = if d == 1 {
            (bezier(x[k], h, h, x[k + 1]), axis(0))
        } else {
            (axis(0), axis(1))
        };
        std::array::from_fn(|i| [bx[i], by[i]])
    }

    /// The exact bounding box of the drawn curves ([`Curves::bezier_xy`]): `(low, high)`
    /// corners. Never empty: an empty batch gets the unit square, and a side of zero
    /// extent (a batch of points, or of one horizontal line) a thousandth of the other's,
    /// or of the magnitude, so that there is an area to show.
    pub fn bounds_xy(&self) -> ([f64; 2], [f64; 2]) {
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        for s in 0..self.len() {
            for k in 0..self.segments(s) {
                let b = self.bezier_xy(s, k);
                for c in 0..2 {
                    let (a, z) = bezier_range(b.map(|p| p[c]));
                    lo[c] = lo[c].min(a);
                    hi[c] = hi[c].max(z);
                }
            }
        }
        if self.is_empty() {
            (lo, hi) = ([0.0; 2], [1.0; 2]);
        }
        let size = (hi[0] - lo[0]).max(hi[1] - lo[1]);
        let size = if size > 0.0 {
            size
        } else {
            lo[0].abs().max(lo[1].abs()).max(1.0)
        };
        for c in 0..2 {
            if hi[c] - lo[c] < 1e-6 * size {
                (lo[c], hi[c]) = (lo[c] - 0.5e-3 * size, hi[c] + 0.5e-3 * size);
            }
        }
        (lo, hi)
    }

    /// Evaluates spline `s` at knot parameter `x`: beyond the ends an open spline continues
    /// its end cubics (as SciPy extrapolates); a periodic one wraps around.
    ///
    /// With `u = (x - x_k) / h_k` in segment `k`:
    /// `p = H0 P_k + h_k H1 m_k + h_k H2 m_{k+1} + H3 P_{k+1}`, `p' = (...)' / h_k`,
    /// `p'' = (...)'' / h_k²`.
    pub fn eval(&self, s: usize, x: f64) -> Evaluation {
        let knots = self.knots(s);
        let (first, last) = (knots[0], knots[knots.len() - 1]);
        let x = if self.closed[s] {
            first + (x - first).rem_euclid(last - first)
        } else {
            x
        };
        let k = knots
            .partition_point(|&v| v <= x)
            .saturating_sub(1)
            .min(knots.len() - 2);
        let h = knots[k + 1] - knots[k];
        let u = (x - knots[k]) / h;
        let (w, w1, w2) = (bases(u), bases_d1(u), bases_d2(u));
        let (p, m, d) = (self.points(s), self.slopes(s), self.dim);
        let mut e = Evaluation {
            value: [0.0; MAX_DIM],
            d1: [0.0; MAX_DIM],
            d2: [0.0; MAX_DIM],
        };
        for c in 0..d {
            let (p0, p1) = (p[k * d + c], p[(k + 1) * d + c]);
            let (d0, d1) = (h * m[k * d + c], h * m[(k + 1) * d + c]);
            e.value[c] = combine(w, p0, d0, d1, p1);
            e.d1[c] = combine(w1, p0, d0, d1, p1) / h;
            e.d2[c] = combine(w2, p0, d0, d1, p1) / (h * h);
        }
        e
    }
}

/// The range of one coordinate of a cubic Bézier over [0, 1]: its ends and the zeros of
/// its derivative inside.
fn bezier_range(b: [f64; 4]) -> (f64, f64) {
    let at = |u: f64| {
        let v = 1.0 - u;
        v * v * v * b[0] + 3.0 * v * v * u * b[1] + 3.0 * v * u * u * b[2] + u * u * u * b[3]
    };
    // B'(u) / 3 = a u² + 2 c u + e.
    let (a, c, e) = (
        b[3] - 3.0 * b[2] + 3.0 * b[1] - b[0],
        b[2] - 2.0 * b[1] + b[0],
        b[1] - b[0],
    );
    let mut roots = Vec::with_capacity(2);
    if a.abs() > 1e-12 * (c.abs() + e.abs()) {
        let disc = c * c - a * e;
        if disc >= 0.0 {
            let r = disc.sqrt();
            roots.extend([(-c + r) / a, (-c - r) / a]);
        }
    } else if c != 0.0 {
        roots.push(-e / (2.0 * c));
    }
    roots
        .into_iter()
        .filter(|u| *u > 0.0 && *u < 1.0)
        .map(at)
        .chain([b[0], b[3]])
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        })
}
