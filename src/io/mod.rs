//! Files in and out: JSON and CSV input; CSV, JSON and NPY output, written atomically.

mod atomic;
pub mod csv;
pub mod json;
pub mod npy;

use std::io::Read;
use std::path::Path;

pub use atomic::AtomicFile;

use crate::batch::{Batch, End};
use crate::error::{Error, Result};
use crate::knots::Knots;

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
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// `spline,segment,t,x,y,...` rows with a header.
    Csv,
    /// `{"splines": [{"t": [...], "points": [[...]], "derivatives": [[...]]}]}`.
    Json,
    /// One float32 array of shape (samples, dim), offsets in a sibling `.offsets.npy`.
    Npy,
}

/// Coordinate names for CSV headers.
pub(crate) const AXES: [&str; 4] = ["x", "y", "z", "w"];
