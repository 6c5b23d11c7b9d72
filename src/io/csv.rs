//! CSV input (`spline,x[,y[,z[,w]]]` rows, an optional header) and output
//! (`spline,segment,t,x,y,...` with a header), the output a [`Sink`] written chunk by chunk.

use std::io::Write;
use std::path::PathBuf;

use super::{AXES, AtomicFile, Defaults};
use crate::batch::{Batch, MAX_DIM};
use crate::curves::Curves;
use crate::error::{Error, Problem, Result};
use crate::samples::{ChunkOut, Sink, Value};
use crate::sampling::{Derivatives, Layout};

/// Parses CSV rows into a batch; rows with the same label in the first column form one
/// spline, in order. Every spline takes `defaults`. The first row is a header when none of
/// its fields is a number; any other row that does not parse is an error naming its line.
/// Quoted fields and CRLF line ends are accepted; blank lines and lines starting with `#`
/// are skipped.
pub fn parse(text: &str, defaults: &Defaults) -> Result<Batch> {
    let mut reader = ::csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .trim(::csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(text.as_bytes());
    let mut batch: Option<Batch> = None;
    let mut seen = std::collections::HashSet::new();
    let mut label = String::new();
    let mut points: Vec<f64> = Vec::new();
    let mut first_row = true;
    let mut record = ::csv::StringRecord::new();
    loop {
        match reader.read_record(&mut record) {
            Ok(true) => {}
            Ok(false) => break,
            Err(e) => return Err(Error::Parse(format!("{e}"))),
        }
        let number = record.position().map_or(0, ::csv::Position::line);
        if record.iter().all(str::is_empty) {
            continue;
        }
        let is_header =
            std::mem::take(&mut first_row) && record.iter().all(|f| f.parse::<f64>().is_err());
        if is_header {
            continue;
        }
        let id = &record[0];
        let values: Vec<&str> = record.iter().skip(1).collect();
        let coords = values
            .iter()
            .map(|v| {
                v.parse::<f64>()
                    .map_err(|_| Error::Parse(format!("line {number}: '{v}' is not a number")))
            })
            .collect::<Result<Vec<f64>>>()?;
        if coords.is_empty() || coords.len() > MAX_DIM {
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
            if !seen.insert(id.to_owned()) {
                return Err(Error::Parse(format!(
                    "line {number}: rows of spline '{id}' are not contiguous"
                )));
            }
            id.clone_into(&mut label);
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

/// CSV output: the header when the layout is known, then one row per sample, each chunk's
/// rows formatted in parallel and written in order.
pub struct Writer<'a> {
    out: &'a mut dyn Write,
    name: PathBuf,
    curves: &'a Curves,
    layout: Option<Layout>,
}

impl<'a> Writer<'a> {
    /// Writes to `out` (named `name` in errors) the samples of `curves`.
    pub fn new(out: &'a mut dyn Write, name: PathBuf, curves: &'a Curves) -> Self {
        Writer {
            out,
            name,
            curves,
            layout: None,
        }
    }
}

impl<T: Value> Sink<T> for Writer<'_> {
    fn begin(&mut self, layout: &Layout) -> Result<()> {
        write_header(self.out, layout.dim, layout.derivatives)
            .map_err(|e| Error::io(&self.name, e))?;
        self.layout = Some(layout.clone());
        Ok(())
    }

    fn chunk(&mut self, chunk: &ChunkOut<'_, T>) -> Result<()> {
        let layout = self.layout.as_ref().expect("begin comes first");
        write_chunk(self.out, self.curves, layout, chunk).map_err(|e| Error::io(&self.name, e))
    }
}

impl<T: Value> super::Writer<T> for Writer<'_> {
    fn finish(self: Box<Self>) -> Result<Vec<AtomicFile>> {
        Ok(Vec::new())
    }
}

/// Writes the header row: `spline,segment,t,x,y,...` (then `dx,dy,...` and `ddx,ddy,...`
/// with derivatives).
fn write_header(out: &mut dyn Write, dim: usize, derivatives: Derivatives) -> std::io::Result<()> {
    write!(out, "spline,segment,t")?;
    for prefix in ["", "d", "dd"].iter().take(derivatives.arrays()) {
        for axis in &AXES[..dim] {
            write!(out, ",{prefix}{axis}")?;
        }
    }
    writeln!(out)
}

/// Writes one row per sample of `chunk`.
fn write_chunk<T: Value>(
    out: &mut dyn Write,
    curves: &Curves,
    layout: &Layout,
    chunk: &ChunkOut<'_, T>,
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
            format_rows(&mut text, curves, layout, chunk, rows).map(|()| text)
        })
        .collect::<std::io::Result<_>>()?;
    text.iter().try_for_each(|t| out.write_all(t))
}

/// Rows formatted by one parallel task.
const ROWS_PER_PIECE: usize = 1 << 15;

/// Formats the rows of samples `rows` (a sub-range of `chunk.samples`).
fn format_rows<T: Value>(
    out: &mut Vec<u8>,
    curves: &Curves,
    layout: &Layout,
    chunk: &ChunkOut<'_, T>,
    rows: std::ops::Range<usize>,
) -> std::io::Result<()> {
    let dim = layout.dim;
    let offsets = &layout.offsets;
    let mut s = offsets
        .partition_point(|&o| o <= rows.start)
        .saturating_sub(1);
    for i in rows {
        while i >= offsets[s + 1] {
            s += 1;
        }
        let n = i - chunk.samples.start;
        let (segment, t) = layout.parameter(curves, s, i - offsets[s]);
        write!(out, "{s},{segment},{t}")?;
        let arrays = [
            Some(chunk.points),
            chunk.derivatives,
            chunk.second_derivatives,
        ];
        for d in arrays.into_iter().flatten() {
            for &v in &d[n * dim..(n + 1) * dim] {
                // As NumPy and Python write them: inf, -inf and nan.
                if v.nan() {
                    out.write_all(b",nan")?;
                } else {
                    write!(out, ",{v}")?;
                }
            }
        }
        writeln!(out)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A first row with a number in it is data: a typo there is an error naming line 1,
    /// not a header silently dropped.
    #[test]
    fn a_header_is_a_row_without_numbers() {
        let d = Defaults::default();
        let e = parse("0,1,2x\n0,2,3\n0,4,1\n", &d).unwrap_err().to_string();
        assert!(e.contains("line 1") && e.contains("'2x'"), "{e}");
        let b = parse("spline,x,y\r\n0,1,2\r\n0,2,3\r\n", &d).unwrap();
        assert_eq!(b.total_points(), 2);
        let b = parse("\"a\",1,2\n\"a\",\"2\",3\n# note\n\nb,0,0\nb,1,1\n", &d).unwrap();
        assert_eq!((b.len(), b.total_points()), (2, 4));
        let e = parse("spline,x\nlabel,x\n", &d).unwrap_err().to_string();
        assert!(e.contains("line 2") && e.contains("'x'"), "{e}");
    }
}
