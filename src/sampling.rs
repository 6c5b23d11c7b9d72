//! How a batch is sampled ([`Sampling`], [`Derivatives`]) and where each sample lands
//! ([`Layout`]): the description every evaluator produces and every consumer checks.

use std::ops::Range;

use crate::curves::Curves;
use crate::error::{Error, Result};

/// Where along each spline the samples are taken (DESIGN.md §3, "Sampling").
///
/// Today one rule; sampling by tolerance and at the caller's parameters are planned as
/// further variants, each giving a [`Layout`] that records what it chose.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Sampling {
    /// `S` samples per segment at `u = j / S` (`j = 0..S`), then each spline's final knot:
    /// a spline of `m` segments gives `m·S + 1` samples.
    PerSegment(u32),
}

impl Sampling {
    /// `S` samples per segment.
    pub fn per_segment(samples: u32) -> Self {
        Sampling::PerSegment(samples)
    }

    /// Refuses a sampling that cannot produce samples (`S = 0`).
    pub fn validate(&self) -> Result<()> {
        match *self {
            Sampling::PerSegment(0) => Err(Error::Invalid(
                "samples per segment must be at least 1".into(),
            )),
            Sampling::PerSegment(_) => Ok(()),
        }
    }
}

impl std::fmt::Display for Sampling {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Sampling::PerSegment(s) => write!(f, "{s} samples per segment"),
        }
    }
}

/// Which derivatives each sample carries besides its position.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub enum Derivatives {
    /// Positions only.
    #[default]
    None,
    /// Positions and first derivatives with respect to the knot parameter.
    First,
}

impl Derivatives {
    /// Whether first derivatives are included.
    pub fn first(self) -> bool {
        self == Derivatives::First
    }

    /// `First` when `yes`, else `None`.
    pub fn from_flag(yes: bool) -> Self {
        if yes {
            Derivatives::First
        } else {
            Derivatives::None
        }
    }
}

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
}

impl Layout {
    /// The layout of `curves` sampled by `sampling`, refusing an invalid sampling and totals
    /// that overflow or could never be addressed.
    pub fn new(curves: &Curves, sampling: &Sampling, derivatives: Derivatives) -> Result<Self> {
        sampling.validate()?;
        let Sampling::PerSegment(per) = *sampling;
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
        })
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
    pub fn check_matches(&self, curves: &Curves) -> Result<()> {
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

    /// Sample `i` of spline `s`: the segment it lies in and its knot parameter `t`.
    pub fn parameter(&self, curves: &Curves, s: usize, i: usize) -> (usize, f64) {
        let Sampling::PerSegment(per) = self.sampling;
        parameter(curves.knots(s), i, per as usize)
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
}
