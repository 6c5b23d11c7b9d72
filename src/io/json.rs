//! JSON input (`{"splines": [{"points": [[x, y], ...], ...}]}`) and output, the output a
//! [`Sink`] that streams spline by spline.

use std::io::Write;
use std::path::PathBuf;

use serde::Deserialize;

use super::{AtomicFile, Defaults};
use crate::batch::{Batch, End, MAX_DIM};
use crate::curves::Curves;
use crate::error::{Error, Problem, Result};
use crate::knots::Knots;
use crate::samples::{ChunkOut, Sink, Value};
use crate::sampling::Layout;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct InputFile {
    splines: Vec<InputSpline>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct InputSpline {
    points: Vec<Vec<f64>>,
    end: Option<serde_json::Value>,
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

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ParameterFile {
    at: Vec<Vec<f64>>,
}

/// Parses `{"at": [[t, ...], ...]}`: one list of parameters per spline.
pub fn parse_parameters(text: &str) -> Result<Vec<Vec<f64>>> {
    let file: ParameterFile =
        serde_json::from_str(text).map_err(|e| Error::Parse(e.to_string()))?;
    Ok(file.at)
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
        (None, Some(end)) => End::from_json(end)?,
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

/// JSON output, `{"splines": [{"t": [...], "points": [[...]], "derivatives": [[...]]}]}`,
/// written spline by spline as chunks arrive: a spline's arrays are written once all of
/// its samples are in, so only a spline that straddles two chunks is held back.
pub struct Writer<'a, T = f32> {
    out: &'a mut dyn Write,
    name: PathBuf,
    curves: &'a Curves,
    layout: Option<Layout>,
    /// The next spline to write.
    next: usize,
    /// The samples of spline `next` from earlier chunks: positions and each order of
    /// derivatives.
    held: [Vec<T>; 3],
}

impl<'a, T: Value> Writer<'a, T> {
    /// Writes to `out` (named `name` in errors) the samples of `curves`.
    pub fn new(out: &'a mut dyn Write, name: PathBuf, curves: &'a Curves) -> Self {
        Writer {
            out,
            name,
            curves,
            layout: None,
            next: 0,
            held: Default::default(),
        }
    }

    fn take_chunk(&mut self, chunk: &ChunkOut<'_, T>) -> std::io::Result<()> {
        let layout = self.layout.as_ref().expect("begin comes first");
        let (dim, offsets) = (layout.dim, &layout.offsets);
        let arrays = [
            Some(chunk.points),
            chunk.derivatives,
            chunk.second_derivatives,
        ];
        let mut at = chunk.samples.start;
        while at < chunk.samples.end {
            let s = self.next;
            let end = offsets[s + 1].min(chunk.samples.end);
            let local = (at - chunk.samples.start) * dim..(end - chunk.samples.start) * dim;
            let parts = arrays.map(|a| a.map(|a| &a[local.clone()]));
            if end < offsets[s + 1] || !self.held[0].is_empty() {
                // The spline started in an earlier chunk or goes on in the next one.
                for (held, part) in self.held.iter_mut().zip(parts) {
                    held.extend_from_slice(part.unwrap_or_default());
                }
            }
            if end == offsets[s + 1] {
                let whole = if self.held[0].is_empty() {
                    parts
                } else {
                    let held = &self.held;
                    std::array::from_fn(|i| parts[i].map(|_| &held[i][..]))
                };
                spline(self.out, self.curves, layout, s, whole)?;
                self.next += 1;
                self.held.iter_mut().for_each(Vec::clear);
            }
            at = end;
        }
        Ok(())
    }
}

/// Writes spline `s` whole: its parameters, positions and derivatives (`arrays`:
/// positions, first and second derivatives, the last two where asked for).
fn spline<T: Value>(
    out: &mut dyn Write,
    curves: &Curves,
    layout: &Layout,
    s: usize,
    arrays: [Option<&[T]>; 3],
) -> std::io::Result<()> {
    if s > 0 {
        out.write_all(b",")?;
    }
    out.write_all(b"\n{\"t\": [")?;
    for (i, (_, t)) in layout.parameters(curves, s).enumerate() {
        write!(out, "{}{t}", if i > 0 { "," } else { "" })?;
    }
    const KEYS: [&str; 3] = ["points", "derivatives", "second_derivatives"];
    for (i, (key, values)) in KEYS.iter().zip(arrays).enumerate() {
        if let Some(values) = values {
            write!(out, "{}\"{key}\": ", if i == 0 { "], " } else { ", " })?;
            rows(out, values, layout.dim)?;
        }
    }
    out.write_all(b"}")
}

impl<T: Value> Sink<T> for Writer<'_, T> {
    fn begin(&mut self, layout: &Layout) -> Result<()> {
        self.layout = Some(layout.clone());
        self.out
            .write_all(b"{\"splines\": [")
            .map_err(|e| Error::io(&self.name, e))
    }

    fn chunk(&mut self, chunk: &ChunkOut<'_, T>) -> Result<()> {
        self.take_chunk(chunk).map_err(|e| Error::io(&self.name, e))
    }
}

impl<T: Value> super::Writer<T> for Writer<'_, T> {
    fn finish(self: Box<Self>) -> Result<Vec<AtomicFile>> {
        debug_assert!(
            self.layout
                .as_ref()
                .is_none_or(|l| self.next == l.splines())
        );
        self.out
            .write_all(b"\n]}\n")
            .map_err(|e| Error::io(&self.name, e))?;
        Ok(Vec::new())
    }
}

/// `[[x, y], ...]`: the samples in `values`, `dim` a row (NaN and infinities as `null`).
fn rows<T: Value>(out: &mut dyn Write, values: &[T], dim: usize) -> std::io::Result<()> {
    out.write_all(b"[")?;
    for (i, row) in values.chunks_exact(dim).enumerate() {
        out.write_all(if i > 0 { b",[" } else { b"[" })?;
        for (c, v) in row.iter().enumerate() {
            let sep = if c > 0 { "," } else { "" };
            // JSON has no NaN or infinity: a value outside the knots under `--extrapolate
            // nan`, or one past the float's range far outside them, is null.
            if !v.finite() {
                write!(out, "{sep}null")?;
            } else {
                write!(out, "{sep}{v}")?;
            }
        }
        out.write_all(b"]")?;
    }
    out.write_all(b"]")
}
