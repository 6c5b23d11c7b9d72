//! JSON input (`{"splines": [{"points": [[x, y], ...], ...}]}`) and output.

use std::io::Write;

use serde::Deserialize;

use super::Defaults;
use crate::batch::{Batch, End, MAX_DIM};
use crate::curves::Curves;
use crate::error::{Error, Problem, Result};
use crate::knots::Knots;
use crate::samples::{Samples, parameters};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct InputFile {
    splines: Vec<InputSpline>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct InputSpline {
    points: Vec<Vec<f64>>,
    end: Option<String>,
    start_tangent: Option<Vec<f64>>,
    end_tangent: Option<Vec<f64>>,
    tangents: Option<Vec<Vec<f64>>>,
    knots: Option<InputKnots>,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum InputKnots {
    Name(String),
    Values(Vec<f64>),
}

/// Parses a JSON batch; malformed JSON is reported with its line and column.
pub fn parse(text: &str, defaults: &Defaults) -> Result<Batch> {
    let file: InputFile = serde_json::from_str(text).map_err(|e| Error::Parse(e.to_string()))?;
    let dim = file
        .splines
        .first()
        .and_then(|s| s.points.first())
        .map_or(2, Vec::len);
    if !(1..=MAX_DIM).contains(&dim) {
        return Err(Error::spline(
            0,
            Problem::Dimension {
                point: 0,
                found: dim,
                expected: format!("1 to {MAX_DIM}"),
            },
        ));
    }
    let mut batch = Batch::new(dim)?;
    let mut flat = Vec::new();
    for (index, spline) in file.splines.into_iter().enumerate() {
        let (end, knots) =
            convert(&spline, dim, defaults, &mut flat).map_err(|p| Error::spline(index, p))?;
        batch.push(&flat, end, &knots)?;
    }
    Ok(batch)
}

/// Flattens `rows` of `dim` numbers into `out`.
fn flatten(rows: &[Vec<f64>], dim: usize, out: &mut Vec<f64>) -> Result<(), Problem> {
    out.clear();
    for (point, row) in rows.iter().enumerate() {
        if row.len() != dim {
            return Err(Problem::Dimension {
                point,
                found: row.len(),
                expected: dim.to_string(),
            });
        }
        out.extend_from_slice(row);
    }
    Ok(())
}

fn vector(name: &str, v: Option<&Vec<f64>>, dim: usize) -> Result<[f64; MAX_DIM], Problem> {
    let mut out = [0.0; MAX_DIM];
    if let Some(v) = v {
        if v.len() != dim {
            return Err(Problem::Conflict(format!(
                "{name} has {} coordinates, expected {dim}",
                v.len()
            )));
        }
        out[..dim].copy_from_slice(v);
    }
    Ok(out)
}

fn convert(
    s: &InputSpline,
    dim: usize,
    defaults: &Defaults,
    flat: &mut Vec<f64>,
) -> Result<(End, Knots), Problem> {
    flatten(&s.points, dim, flat)?;
    let knots = match &s.knots {
        None => defaults.knots.clone(),
        Some(InputKnots::Name(n)) => Knots::from_name(n)?,
        Some(InputKnots::Values(v)) => Knots::Explicit(v.clone()),
    };
    let has_end_tangents = s.start_tangent.is_some() || s.end_tangent.is_some();
    let end = match (&s.tangents, &s.end) {
        (Some(_), Some(_)) => {
            return Err(Problem::Conflict("explicit tangents exclude end".into()));
        }
        (Some(_), None) if has_end_tangents => {
            return Err(Problem::Conflict(
                "explicit tangents exclude start_tangent and end_tangent".into(),
            ));
        }
        (Some(t), None) => {
            let mut v = Vec::new();
            flatten(t, dim, &mut v).map_err(|p| match p {
                Problem::Dimension { point, found, .. } => Problem::Conflict(format!(
                    "tangent {point} has {found} coordinates, expected {dim}"
                )),
                p => p,
            })?;
            End::Tangents(v)
        }
        (None, Some(name)) => End::from_name(name)?,
        (None, None) => defaults.end.clone(),
    };
    let end = match end {
        End::Clamped { .. } => End::Clamped {
            start: vector("start_tangent", s.start_tangent.as_ref(), dim)?,
            end: vector("end_tangent", s.end_tangent.as_ref(), dim)?,
        },
        _ if has_end_tangents => {
            return Err(Problem::Conflict(format!(
                "start_tangent and end_tangent need end \"clamped\", not \"{}\"",
                end.name()
            )));
        }
        end => end,
    };
    Ok((end, knots))
}

/// Writes samples as `{"splines": [{"t": [...], "points": [[...]], "derivatives": [[...]]}]}`.
pub fn write(
    out: &mut (impl Write + ?Sized),
    curves: &Curves,
    samples_per_segment: u32,
    samples: &Samples,
) -> std::io::Result<()> {
    let dim = samples.dim;
    out.write_all(b"{\"splines\": [")?;
    for s in 0..curves.len() {
        if s > 0 {
            out.write_all(b",")?;
        }
        out.write_all(b"\n{\"t\": [")?;
        for (i, (_, t)) in parameters(curves, s, samples_per_segment).enumerate() {
            write!(out, "{}{t}", if i > 0 { "," } else { "" })?;
        }
        out.write_all(b"], \"points\": ")?;
        rows(
            out,
            &samples.points,
            dim,
            samples.offsets[s]..samples.offsets[s + 1],
        )?;
        if let Some(d) = &samples.derivatives {
            out.write_all(b", \"derivatives\": ")?;
            rows(out, d, dim, samples.offsets[s]..samples.offsets[s + 1])?;
        }
        out.write_all(b"}")?;
    }
    out.write_all(b"\n]}\n")
}

fn rows(
    out: &mut (impl Write + ?Sized),
    values: &[f32],
    dim: usize,
    range: std::ops::Range<usize>,
) -> std::io::Result<()> {
    out.write_all(b"[")?;
    for i in range.clone() {
        out.write_all(if i > range.start { b",[" } else { b"[" })?;
        for c in 0..dim {
            write!(
                out,
                "{}{}",
                if c > 0 { "," } else { "" },
                values[i * dim + c]
            )?;
        }
        out.write_all(b"]")?;
    }
    out.write_all(b"]")
}
