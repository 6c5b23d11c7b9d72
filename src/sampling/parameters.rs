//! The caller's knot parameters, per spline ([`Parameters`]): what [`super::Sampling::At`]
//! samples at, and what a placement within a tolerance records.

use crate::error::{Error, Result};

/// Parameters per spline: spline `s` has `values[offsets[s]..offsets[s + 1]]`, any order,
/// any count (none included).
#[derive(Debug, Clone, PartialEq)]
pub struct Parameters {
    values: Vec<f64>,
    offsets: Vec<usize>,
}

impl Parameters {
    /// Parameters from flat `values` and `offsets` (the first of each spline, then the
    /// total), refusing offsets that do not start at 0, decrease or pass the end, and
    /// NaN or infinite values.
    pub fn new(values: Vec<f64>, offsets: Vec<usize>) -> Result<Self> {
        let bad = offsets.first() != Some(&0)
            || offsets.last() != Some(&values.len())
            || offsets.windows(2).any(|w| w[1] < w[0]);
        if bad {
            return Err(Error::Invalid(format!(
                "parameter offsets must rise from 0 to the {} parameters",
                values.len()
            )));
        }
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            let s = offsets.partition_point(|&o| o <= i) - 1;
            return Err(Error::Invalid(format!(
                "spline {s}: parameter {} is not finite ({})",
                i - offsets[s],
                values[i]
            )));
        }
        Ok(Parameters { values, offsets })
    }

    /// Parameters from one list per spline.
    pub fn from_lists(lists: &[Vec<f64>]) -> Result<Self> {
        let mut offsets = vec![0];
        for l in lists {
            offsets.push(offsets[offsets.len() - 1] + l.len());
        }
        Parameters::new(lists.concat(), offsets)
    }

    /// Number of splines.
    pub fn splines(&self) -> usize {
        self.offsets.len() - 1
    }

    /// The parameters of spline `s`.
    pub fn spline(&self, s: usize) -> &[f64] {
        &self.values[self.offsets[s]..self.offsets[s + 1]]
    }

    /// All parameters, spline after spline.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// The first parameter of each spline, then the total.
    pub fn offsets(&self) -> &[usize] {
        &self.offsets
    }
}
