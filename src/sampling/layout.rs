//! Where each sample lands ([`Layout`]): the description every evaluator produces and
//! every consumer checks, and the parameter of each sample under each [`Sampling`] rule.

use std::ops::Range;
use std::sync::Arc;

use super::parameters::Parameters;
use super::tolerance::{self, Placement};
use super::{Derivatives, Extrapolate, Sampling};
use crate::curves::Curves;
use crate::error::{Error, Result};

/// Where the samples of a batch lie: spline `s` owns samples `offsets[s]..offsets[s + 1]`,
/// each of `dim` f32 (or f64) values, in input order; `sampling` and `derivatives` say how
/// they were taken. Every evaluation returns one, and consumers (writers, the checker)
/// read it instead of being told again.
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// How the samples were placed.
    pub sampling: Sampling,
    /// Which derivatives were computed.
    pub derivatives: Derivatives,
    /// Coordinates per sample.
    pub dim: usize,
    /// Start of each spline's samples, and the total at the end.
    pub offsets: Vec<usize>,
    /// For [`Sampling::Tolerance`], where each sample was placed.
    pub placement: Option<Arc<Placement>>,
}

impl Layout {
    /// The layout of `curves` sampled by `sampling`, refusing an invalid sampling and totals
    /// that overflow or could never be addressed.
    pub fn new(curves: &Curves, sampling: &Sampling, derivatives: Derivatives) -> Result<Self> {
        sampling.validate()?;
        let per = match sampling {
            Sampling::PerSegment(per) => *per,
            Sampling::At { parameters, .. } => {
                if parameters.splines() != curves.len() {
                    return Err(Error::Invalid(format!(
                        "parameters are given for {} splines, the batch has {}",
                        parameters.splines(),
                        curves.len()
                    )));
                }
                return Ok(Layout {
                    sampling: sampling.clone(),
                    derivatives,
                    dim: curves.dim(),
                    offsets: parameters.offsets().to_vec(),
                    placement: None,
                });
            }
            Sampling::Tolerance(t) => {
                let placement = tolerance::place(curves, *t)?;
                return Ok(Layout::placed(curves, *t, derivatives, placement));
            }
        };
        let s = u128::from(per);
        let mut total: u128 = 0;
        let mut offsets = Vec::with_capacity(curves.len() + 1);
        offsets.push(0);
        for spline in 0..curves.len() {
            total += curves.segments(spline) as u128 * s + 1;
            let bytes = total * curves.dim() as u128 * 4;
            if bytes > isize::MAX as u128 {
                return Err(Error::TooLarge {
                    what: format!("{sampling}"),
                    bytes,
                });
            }
            offsets.push(total as usize);
        }
        Ok(Layout {
            sampling: sampling.clone(),
            derivatives,
            dim: curves.dim(),
            offsets,
            placement: None,
        })
    }

    /// The layout of `curves` sampled within `tolerance`, where `placement` placed them.
    pub(crate) fn placed(
        curves: &Curves,
        tolerance: f64,
        derivatives: Derivatives,
        placement: Placement,
    ) -> Self {
        Layout {
            sampling: Sampling::Tolerance(tolerance),
            derivatives,
            dim: curves.dim(),
            offsets: placement.parameters.offsets().to_vec(),
            placement: Some(Arc::new(placement)),
        }
    }

    /// Total samples.
    pub fn len(&self) -> usize {
        self.offsets.last().copied().unwrap_or(0)
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Number of splines.
    pub fn splines(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// The samples of spline `s`.
    pub fn spline(&self, s: usize) -> Range<usize> {
        self.offsets[s]..self.offsets[s + 1]
    }

    /// Floats of one array (positions, or one order of derivatives).
    pub fn floats(&self) -> usize {
        self.len() * self.dim
    }

    /// Refuses a layout that is not the one `curves` gives under its own sampling: samples
    /// made for another batch, or with another `S`, would be misread.
    /// A layout placed within a tolerance is checked for its shape (every spline's samples
    /// start at its first knot, end at its last, and a segment table to match: a sample
    /// or more a segment, each spline's first segment at its first sample) rather than
    /// placed again.
    pub fn check_matches(&self, curves: &Curves) -> Result<()> {
        if let (Sampling::Tolerance(_), Some(placement)) = (&self.sampling, &self.placement) {
            let (p, segments) = (&placement.parameters, &placement.segments);
            let fits = self.dim == curves.dim()
                && p.splines() == curves.len()
                && p.offsets() == self.offsets
                && segments.len() == curves.total_segments() + 1
                && segments.windows(2).all(|w| w[0] < w[1])
                && segments.last() == Some(&self.len())
                && (0..curves.len()).all(|s| {
                    let (x, t) = (curves.knots(s), p.spline(s));
                    segments[curves.node_offsets()[s] - s] == self.offsets[s]
                        && t.len() > curves.segments(s)
                        && t[0] == x[0]
                        && t[t.len() - 1] == x[x.len() - 1]
                });
            if fits {
                return Ok(());
            }
        }
        let want = Layout::new(curves, &self.sampling, self.derivatives)?;
        if *self != want {
            return Err(Error::Invalid(format!(
                "samples laid out for {} splines of dim {} ({} samples, {}) do not match the \
                 curves ({} splines of dim {}, {} samples)",
                self.splines(),
                self.dim,
                self.len(),
                self.sampling,
                want.splines(),
                want.dim,
                want.len()
            )));
        }
        Ok(())
    }

    /// Refuses arrays that are not this layout's: `points`, and each order of derivatives
    /// the layout has (only those), `floats()` values each.
    pub fn check_arrays(
        &self,
        points: usize,
        derivatives: Option<usize>,
        second_derivatives: Option<usize>,
    ) -> Result<()> {
        let floats = self.floats();
        let d = self.derivatives;
        let want = (
            floats,
            d.first().then_some(floats),
            d.second().then_some(floats),
        );
        let given = (points, derivatives, second_derivatives);
        if given != want {
            return Err(Error::Invalid(format!(
                "arrays of {given:?} values for a layout of {want:?}"
            )));
        }
        Ok(())
    }

    /// Sample `i` of spline `s`: the segment it is evaluated in and its knot parameter `t`
    /// (for given parameters, the caller's own).
    pub fn parameter(&self, curves: &Curves, s: usize, i: usize) -> (usize, f64) {
        match &self.sampling {
            Sampling::PerSegment(per) => parameter(curves.knots(s), i, *per as usize),
            Sampling::At {
                parameters,
                extrapolate,
            } => {
                let t = parameters.spline(s)[i];
                let x = curves.knots(s);
                let placed = extrapolate.place(x, curves.is_closed(s), t).unwrap_or(t);
                (segment_of(x, placed), t)
            }
            Sampling::Tolerance(_) => {
                let placement = self.placement.as_ref().expect("placed with the layout");
                let t = placement.parameters.spline(s)[i];
                // The spline's segments are numbered from its first node less the splines
                // before it (each has one node more than segments).
                let g = curves.node_offsets()[s] - s;
                let starts = &placement.segments[g..g + curves.segments(s)];
                let sample = self.offsets[s] + i;
                (starts.partition_point(|&o| o <= sample) - 1, t)
            }
        }
    }

    /// The parameters the samples were taken at and how to read them beyond the knots,
    /// where those are not per segment: given ones, or placed within a tolerance.
    pub fn given(&self) -> Option<(&Parameters, Extrapolate)> {
        match &self.sampling {
            Sampling::PerSegment(_) => None,
            Sampling::At {
                parameters,
                extrapolate,
            } => Some((parameters, *extrapolate)),
            Sampling::Tolerance(_) => self
                .placement
                .as_deref()
                .map(|p| (&p.parameters, Extrapolate::Extend)),
        }
    }

    /// Every sample of spline `s`: (its segment, its knot parameter), in order.
    pub fn parameters<'a>(
        &'a self,
        curves: &'a Curves,
        s: usize,
    ) -> impl Iterator<Item = (usize, f64)> + 'a {
        (0..self.offsets[s + 1] - self.offsets[s]).map(move |i| self.parameter(curves, s, i))
    }
}

/// The segment of a spline with knots `x` that parameter `t` is evaluated in: the last
/// whose first knot is at most `t`, the end segments continuing beyond the knots.
pub fn segment_of(x: &[f64], t: f64) -> usize {
    x.partition_point(|&v| v <= t)
        .saturating_sub(1)
        .min(x.len() - 2)
}

/// Sample `i` of a spline with knots `x` at `per` samples per segment: `x_k + j·h_k/S` for
/// `j = 0..S` of each segment `k`, then the final knot.
fn parameter(x: &[f64], i: usize, per: usize) -> (usize, f64) {
    let segments = x.len() - 1;
    if i >= segments * per {
        return (segments - 1, x[segments]);
    }
    let (k, j) = (i / per, i % per);
    (k, x[k] + j as f64 * (x[k + 1] - x[k]) / per as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A spline of m segments gets m·S + 1 samples; the last is its final knot.
    #[test]
    fn offsets_and_parameters() {
        let mut batch = crate::Batch::new(1).unwrap();
        let knots = crate::Knots::Explicit(vec![0.0, 1.0, 3.0]);
        batch
            .push(&[0.0, 1.0, 0.0], crate::End::Natural, &knots)
            .unwrap();
        batch
            .push(&[0.0, 1.0], crate::End::Natural, &crate::Knots::Uniform)
            .unwrap();
        let curves = crate::solve(batch);
        let layout = Layout::new(&curves, &Sampling::PerSegment(4), Derivatives::None).unwrap();
        assert_eq!(layout.offsets, [0, 9, 14]);
        let t: Vec<f64> = layout.parameters(&curves, 0).map(|(_, t)| t).collect();
        assert_eq!(t, [0.0, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 2.5, 3.0]);
        assert_eq!(layout.parameter(&curves, 0, 8), (1, 3.0));
        assert!(Layout::new(&curves, &Sampling::PerSegment(0), Derivatives::None).is_err());
        let other = Layout::new(&curves, &Sampling::PerSegment(5), Derivatives::None).unwrap();
        assert!(other.check_matches(&curves).is_ok());
        let mut wrong = other.clone();
        wrong.offsets[1] += 1;
        assert!(wrong.check_matches(&curves).is_err());
    }

    /// A placed layout made for splines of 2 and 3 segments is refused for splines of 3
    /// and 2 with the same knot ends, which pass the other shape checks, and whose segment
    /// table it would misread (the placed evaluation walks that table).
    #[test]
    fn a_placed_layout_is_refused_for_another_segment_split() {
        let batch = |sizes: [usize; 2]| {
            let mut batch = crate::Batch::new(2).unwrap();
            for n in sizes {
                let p: Vec<f64> = (0..=n)
                    .flat_map(|i| [i as f64, (i * i % 3) as f64])
                    .collect();
                let x: Vec<f64> = (0..=n).map(|i| i as f64 * 6.0 / n as f64).collect();
                batch
                    .push(&p, crate::End::Natural, &crate::Knots::Explicit(x))
                    .unwrap();
            }
            crate::solve(batch)
        };
        let (a, b) = (batch([2, 3]), batch([3, 2]));
        let placed = Layout::new(&a, &Sampling::Tolerance(1e-3), Derivatives::None).unwrap();
        assert!(placed.check_matches(&a).is_ok());
        assert!(placed.offsets[1] > 4 && placed.len() - placed.offsets[1] > 4);
        assert!(placed.check_matches(&b).is_err());
        assert!(
            crate::cpu::evaluate_into(&b, &placed, &mut vec![0.0; placed.floats()], None, None)
                .is_err()
        );
    }
}
