//! CSV input (`spline,x[,y[,z[,w]]]` rows, an optional header) and output
//! (`spline,segment,t,x,y,...` with a header).

use std::io::Write;

use super::{AXES, Defaults};
use crate::batch::{Batch, MAX_DIM};
use crate::curves::Curves;
use crate::error::{Error, Problem, Result};
use crate::samples::{Samples, parameters};

/// Parses CSV rows into a batch; rows with the same label in the first column form one
/// spline, in order. Every spline takes `defaults`. Bad rows are reported with their line.
pub fn parse(text: &str, defaults: &Defaults) -> Result<Batch> {
    let header = first_line(text);
    let mut batch: Option<Batch> = None;
    let mut seen = std::collections::HashSet::new();
    let mut label = "";
    let mut points: Vec<f64> = Vec::new();
    for (number, line) in text.lines().enumerate().map(|(i, l)| (i + 1, l.trim())) {
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let (id, rest) = line.split_once(',').unwrap_or((line, ""));
        let id = id.trim();
        let values: Vec<&str> = rest.split(',').map(str::trim).collect();
        let Ok(coords) = values
            .iter()
            .map(|v| v.parse::<f64>())
            .collect::<Result<Vec<f64>, _>>()
        else {
            if number == header {
                continue; // a header row
            }
            let bad = values
                .iter()
                .find(|v| v.parse::<f64>().is_err())
                .unwrap_or(&"");
            return Err(Error::Parse(format!(
                "line {number}: '{bad}' is not a number"
            )));
        };
        if coords.len() > MAX_DIM {
            return Err(Error::Parse(format!(
                "line {number}: {} coordinates; rows are spline,x[,y[,z[,w]]]",
                coords.len()
            )));
        }
        let b = match batch.as_mut() {
            Some(b) => b,
            None => batch.insert(Batch::new(coords.len())?),
        };
        if id != label {
            if !points.is_empty() {
                b.push(&points, defaults.end.clone(), &defaults.knots)?;
                points.clear();
            }
            if !seen.insert(id) {
                return Err(Error::Parse(format!(
                    "line {number}: rows of spline '{id}' are not contiguous"
                )));
            }
            label = id;
        }
        if coords.len() != b.dim() {
            return Err(Error::spline(
                b.len(),
                Problem::Dimension {
                    point: points.len() / b.dim(),
                    found: coords.len(),
                    expected: b.dim().to_string(),
                },
            ));
        }
        points.extend_from_slice(&coords);
    }
    match batch {
        Some(mut b) => {
            b.push(&points, defaults.end.clone(), &defaults.knots)?;
            Ok(b)
        }
        None => Batch::new(2),
    }
}

/// The number of the first line that is not blank or a comment.
fn first_line(text: &str) -> usize {
    text.lines()
        .position(|l| !l.trim().is_empty() && !l.trim().starts_with('#'))
        .map_or(0, |i| i + 1)
}

/// Writes one row per sample: `spline,segment,t,x,y,...` (then `dx,dy,...` with derivatives).
pub fn write(
    out: &mut impl Write,
    curves: &Curves,
    samples_per_segment: u32,
    samples: &Samples,
) -> std::io::Result<()> {
    let dim = samples.dim;
    write!(out, "spline,segment,t")?;
    for axis in &AXES[..dim] {
        write!(out, ",{axis}")?;
    }
    if samples.derivatives.is_some() {
        for axis in &AXES[..dim] {
            write!(out, ",d{axis}")?;
        }
    }
    writeln!(out)?;
    for s in 0..curves.len() {
        for (i, (segment, t)) in parameters(curves, s, samples_per_segment).enumerate() {
            let at = (samples.offsets[s] + i) * dim;
            write!(out, "{s},{segment},{t}")?;
            for v in &samples.points[at..at + dim] {
                write!(out, ",{v}")?;
            }
            if let Some(d) = &samples.derivatives {
                for v in &d[at..at + dim] {
                    write!(out, ",{v}")?;
                }
            }
            writeln!(out)?;
        }
    }
    Ok(())
}
