//! CSV input (`spline,x[,y[,z[,w]]]` rows, an optional header) and output
//! (`spline,segment,t,x,y,...` with a header).

use std::io::Write;

use super::{AXES, Defaults};
use crate::batch::{Batch, MAX_DIM};
use crate::curves::Curves;
use crate::error::{Error, Problem, Result};
use crate::samples::{ChunkOut, Samples, parameter};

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

/// Writes the header row: `spline,segment,t,x,y,...` (then `dx,dy,...` with derivatives).
pub fn write_header(
    out: &mut (impl Write + ?Sized),
    dim: usize,
    derivatives: bool,
) -> std::io::Result<()> {
    write!(out, "spline,segment,t")?;
    for axis in &AXES[..dim] {
        write!(out, ",{axis}")?;
    }
    if derivatives {
        for axis in &AXES[..dim] {
            write!(out, ",d{axis}")?;
        }
    }
    writeln!(out)
}

/// Writes one row per sample of `chunk` (`offsets` from `sample_offsets`).
pub fn write_chunk(
    out: &mut (impl Write + ?Sized),
    curves: &Curves,
    samples_per_segment: u32,
    offsets: &[usize],
    chunk: &ChunkOut<'_>,
) -> std::io::Result<()> {
    use rayon::prelude::*;
    // Formatting numbers is the slow part: pieces are formatted in parallel, written in order.
    let pieces: Vec<std::ops::Range<usize>> = chunk
        .samples
        .clone()
        .step_by(ROWS_PER_PIECE)
        .map(|start| start..(start + ROWS_PER_PIECE).min(chunk.samples.end))
        .collect();
    let text: Vec<Vec<u8>> = pieces
        .into_par_iter()
        .map(|rows| {
            let mut text = Vec::with_capacity(rows.len() * 48);
            format_rows(&mut text, curves, samples_per_segment, offsets, chunk, rows).map(|()| text)
        })
        .collect::<std::io::Result<_>>()?;
    text.iter().try_for_each(|t| out.write_all(t))
}

/// Rows formatted by one parallel task.
const ROWS_PER_PIECE: usize = 1 << 15;

/// Formats the rows of samples `rows` (a sub-range of `chunk.samples`).
fn format_rows(
    out: &mut Vec<u8>,
    curves: &Curves,
    samples_per_segment: u32,
    offsets: &[usize],
    chunk: &ChunkOut<'_>,
    rows: std::ops::Range<usize>,
) -> std::io::Result<()> {
    let dim = curves.dim();
    let per = samples_per_segment as usize;
    let mut s = offsets
        .partition_point(|&o| o <= rows.start)
        .saturating_sub(1);
    for i in rows {
        while i >= offsets[s + 1] {
            s += 1;
        }
        let n = i - chunk.samples.start;
        let (segment, t) = parameter(curves.knots(s), i - offsets[s], per);
        write!(out, "{s},{segment},{t}")?;
        for v in &chunk.points[n * dim..(n + 1) * dim] {
            write!(out, ",{v}")?;
        }
        if let Some(d) = chunk.derivatives {
            for v in &d[n * dim..(n + 1) * dim] {
                write!(out, ",{v}")?;
            }
        }
        writeln!(out)?;
    }
    Ok(())
}

/// Writes all of `samples`: the header, then one row per sample.
pub fn write(
    out: &mut (impl Write + ?Sized),
    curves: &Curves,
    samples_per_segment: u32,
    samples: &Samples,
) -> std::io::Result<()> {
    write_header(out, samples.dim, samples.derivatives.is_some())?;
    let chunk = ChunkOut {
        samples: 0..samples.len(),
        points: &samples.points,
        derivatives: samples.derivatives.as_deref(),
    };
    write_chunk(out, curves, samples_per_segment, &samples.offsets, &chunk)
}
