//! Solved curves: knots, points and slopes at every node — the control data every
//! evaluator reads.

use crate::basis::{bases, bases_d1, bases_d2, combine};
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
    /// Refuses curves whose slopes (or slopes times knot gaps) overflow f32: the f64
    /// reference handles them, the f32 evaluators (GPU and fast CPU) call this first.
    pub fn check_f32(&self) -> Result<()> {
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
