//! Files in and out: JSON and CSV input; CSV, JSON and NPY output, written atomically.

mod atomic;
pub mod csv;
pub mod json;
pub mod npy;

use std::io::{Read, Write};
use std::path::Path;

pub use atomic::{AtomicFile, remove_pending};

use crate::batch::{Batch, End};
use crate::curves::Curves;
use crate::error::{Error, Result};
use crate::knots::Knots;
use crate::samples::{ChunkOut, Samples, sample_offsets};

/// Defaults for splines that do not say (all CSV splines; JSON splines without the key).
#[derive(Debug, Clone, Default)]
pub struct Defaults {
    /// End condition.
    pub end: End,
    /// Knot spacing.
    pub knots: Knots,
}

/// Reads a batch from `path` (`-` for standard input). The format follows the extension
/// (`.json`, `.csv`); standard input is JSON when it starts with `{`, CSV otherwise.
pub fn read_input(path: &str, defaults: &Defaults) -> Result<Batch> {
    let text = if path == "-" {
        let mut s = String::new();
        std::io::stdin()
            .read_to_string(&mut s)
            .map_err(|e| Error::io("standard input", e))?;
        s
    } else {
        std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?
    };
    let name = if path == "-" { "standard input" } else { path };
    if text.trim().is_empty() {
        return Err(Error::Parse(format!("{name}: the input is empty")));
    }
    let json = match Path::new(path).extension().and_then(|e| e.to_str()) {
        Some("json") => true,
        Some("csv") => false,
        _ if path == "-" => text.trim_start().starts_with('{'),
        other => {
            return Err(Error::Invalid(format!(
                "{name}: unknown input format {:?} (expected .json or .csv)",
                other.unwrap_or("")
            )));
        }
    };
    if json {
        json::parse(&text, defaults).map_err(|e| prefix(name, e))
    } else {
        csv::parse(&text, defaults).map_err(|e| prefix(name, e))
    }
}

/// Puts the file name in front of parse errors.
fn prefix(name: &str, e: Error) -> Error {
    match e {
        Error::Parse(m) => Error::Parse(format!("{name}: {m}")),
        e => e,
    }
}

/// Output formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// `spline,segment,t,x,y,...` rows with a header.
    Csv,
    /// `{"splines": [{"t": [...], "points": [[...]], "derivatives": [[...]]}]}`.
    Json,
    /// One float32 array of shape (samples, dim), offsets in a sibling `.offsets.npy`.
    Npy,
}

/// Writes evaluated samples in `format` to `path` (atomically: all files appear complete or
/// none does) or, without a path, to standard output. `evaluate` runs an evaluator that
/// hands its chunks to the given sink in order; CSV and NPY are written chunk by chunk, so
/// memory stays bounded by the chunk size. Returns the number of samples written.
pub fn write_samples(
    path: Option<&Path>,
    format: Format,
    curves: &Curves,
    samples_per_segment: u32,
    derivatives: bool,
    evaluate: impl FnOnce(&mut dyn FnMut(ChunkOut<'_>) -> Result<()>) -> Result<()>,
) -> Result<usize> {
    let offsets = sample_offsets(curves, samples_per_segment)?;
    let total = offsets[curves.len()];
    let dim = curves.dim();
    let name = path.map_or(Path::new("standard output"), |p| p);
    let err = |e| Error::io(name, e);
    let mut main = path.map(AtomicFile::create).transpose()?;
    let mut siblings = Vec::new();
    let stdout = std::io::stdout();
    let mut console;
    let out: &mut dyn Write = match main.as_mut() {
        Some(file) => file.writer(),
        None if format == Format::Npy => {
            return Err(Error::Invalid(
                "npy output needs a file: give -o OUT.npy".into(),
            ));
        }
        None => {
            console = std::io::BufWriter::with_capacity(1 << 20, stdout.lock());
            &mut console
        }
    };
    match format {
        Format::Json => {
            let mut samples = Samples::zeroed(curves, samples_per_segment, derivatives)?;
            evaluate(&mut |c| {
                samples.store(&c);
                Ok(())
            })?;
            json::write(out, curves, samples_per_segment, &samples).map_err(err)?;
        }
        Format::Csv => {
            csv::write_header(out, dim, derivatives).map_err(err)?;
            evaluate(&mut |c| {
                csv::write_chunk(out, curves, samples_per_segment, &offsets, &c).map_err(err)
            })?;
        }
        Format::Npy => {
            let path = path.expect("npy has a path");
            let sibling = |suffix: &str| {
                let stem = path
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default();
                path.with_file_name(format!("{stem}.{suffix}.npy"))
            };
            let mut starts = AtomicFile::create(sibling("offsets"))?;
            let starts_path = starts.path().to_path_buf();
            let spline_starts: Vec<u64> =
                offsets[..curves.len()].iter().map(|&o| o as u64).collect();
            npy::write_u64(starts.writer(), &spline_starts)
                .map_err(|e| Error::io(&starts_path, e))?;
            let mut slopes = if derivatives {
                Some(AtomicFile::create(sibling("derivatives"))?)
            } else {
                None
            };
            npy::header(out, "<f4", &[total, dim]).map_err(err)?;
            if let Some(f) = slopes.as_mut() {
                let p = f.path().to_path_buf();
                npy::header(f.writer(), "<f4", &[total, dim]).map_err(|e| Error::io(&p, e))?;
            }
            evaluate(&mut |c| {
                npy::write_data(out, c.points).map_err(err)?;
                if let (Some(f), Some(d)) = (slopes.as_mut(), c.derivatives) {
                    let p = f.path().to_path_buf();
                    npy::write_data(f.writer(), d).map_err(|e| Error::io(&p, e))?;
                }
                Ok(())
            })?;
            siblings.push(starts);
            siblings.extend(slopes);
        }
    }
    out.flush().map_err(err)?;
    main.into_iter()
        .chain(siblings)
        .try_for_each(AtomicFile::commit)?;
    Ok(total)
}

/// Coordinate names for CSV headers.
pub(crate) const AXES: [&str; 4] = ["x", "y", "z", "w"];
