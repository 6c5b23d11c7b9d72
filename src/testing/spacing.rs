//! The command's `--spacing D` (`eval`, `check`, `bench`): the parameters D apart along
//! each curve, from its arc length.

use crate::error::shortest;
use crate::memory::ensure_fits;
use crate::{Curves, Error, Parameters, Result};

/// Refuses a `--spacing` that is not positive and finite.
pub fn validate(spacing: f64) -> Result<()> {
    if spacing > 0.0 && spacing.is_finite() {
        Ok(())
    } else {
        Err(Error::Invalid(format!(
            "--spacing must be positive and finite, not {}",
            shortest(spacing)
        )))
    }
}

/// The knot parameters at arc length 0, D, 2D, ... (short of the spline's length) and the
/// final knot, for every spline: `--spacing D` evaluates at them as `--at` does. The
/// samples are counted from the lengths first, and a count whose parameters would not fit
/// in the memory that is free is refused before any is placed.
pub fn parameters(curves: &Curves, spacing: f64) -> Result<Parameters> {
    use rayon::prelude::*;
    validate(spacing)?;
    let segments: Vec<Vec<f64>> = (0..curves.len())
        .into_par_iter()
        .map(|s| curves.segment_lengths(s))
        .collect();
    // The start, the steps below the length, the end: ceil(L / D) + 1 (two at least).
    let count = |length: f64| (length / spacing).ceil().max(1.0) + 1.0;
    let total: f64 = segments.iter().map(|l| count(l.iter().sum())).sum();
    let bytes = if total < u128::MAX as f64 {
        (total * 8.0) as u128
    } else {
        u128::MAX
    };
    ensure_fits(
        &format!(
            "--spacing {}: {} samples",
            shortest(spacing),
            shortest(total)
        ),
        bytes,
    )?;
    let lists: Vec<Vec<f64>> = segments
        .par_iter()
        .enumerate()
        .map(|(s, lengths)| {
            let length: f64 = lengths.iter().sum();
            let x = curves.knots(s);
            // A step within 1e-9 D of the end is the end (the length's own rounding).
            let steps: Vec<f64> = (1..)
                .map(|j| j as f64 * spacing)
                .take_while(|&l| length - l > 1e-9 * spacing)
                .collect();
            let mut t = Vec::with_capacity(steps.len() + 2);
            t.push(x[0]);
            t.extend(curves.parameters_at_lengths(s, &steps, lengths));
            t.push(x[x.len() - 1]);
            t
        })
        .collect();
    Parameters::from_lists(&lists)
}
