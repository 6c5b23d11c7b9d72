//! Files in and out: JSON, CSV and NPY input; CSV, JSON and NPY output, each a [`Sink`]
//! that writes chunk by chunk; SVG and PNG pictures; every file written atomically.

mod atomic;
pub mod csv;
pub mod json;
pub mod npy;
pub mod png;
pub mod svg;

use std::io::{Read, Write};
use std::path::{Path, PathBuf};

pub use atomic::{AtomicFile, remove_pending};

use crate::batch::{Batch, End};
use crate::curves::Curves;
use crate::error::{Error, Result};
use crate::knots::Knots;
use crate::samples::{ChunkOut, Sink, Value};
use crate::sampling::{Derivatives, Layout, Parameters, Sampling};

/// Defaults for splines that do not say (all CSV and NPY splines; JSON splines without the key).
#[derive(Debug, Clone, Default)]
pub struct Defaults {
    /// End condition.
    pub end: End,
    /// Knot spacing.
    pub knots: Knots,
}

/// Reads a batch from `path` (`-` for standard input). The format follows the extension
/// (`.json`, `.csv`, `.npy` with its sibling `.offsets.npy`); standard input is JSON when it
/// starts with `{`, CSV otherwise.
pub fn read_input(path: &str, defaults: &Defaults) -> Result<Batch> {
    let json = if path == "-" {
        None
    } else {
        match Path::new(path).extension().and_then(|e| e.to_str()) {
            Some("npy") => return npy::read_batch(Path::new(path), defaults),
            Some("json") => Some(true),
            Some("csv") => Some(false),
            other => {
                return Err(Error::Invalid(format!(
                    "{path}: unknown input format {:?} (expected .json, .csv or .npy)",
                    other.unwrap_or("")
                )));
            }
        }
    };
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
    parse_input(name, &text, json, defaults)
}

/// Parses the text of an input named `name` (for errors): JSON where `json` says so, CSV
/// where it says not, else JSON when the text starts with `{`. What [`read_input`] does
/// once the text is read, and what the web page does with a dropped file.
pub fn parse_input(
    name: &str,
    text: &str,
    json: Option<bool>,
    defaults: &Defaults,
) -> Result<Batch> {
    if text.trim().is_empty() {
        return Err(Error::Parse(format!("{name}: the input is empty")));
    }
    if json.unwrap_or_else(|| text.trim_start().starts_with('{')) {
        json::parse(text, defaults).map_err(|e| prefix(name, e))
    } else {
        csv::parse(text, defaults).map_err(|e| prefix(name, e))
    }
}

/// Reads the parameters of `--at PARAMS`: JSON `{"at": [[t, ...], ...]}` (one list per
/// spline, any order and length) or NPY (`PARAMS.npy` with `PARAMS.offsets.npy`, see
/// [`npy::read_parameters`]). NaN and infinite parameters are refused.
pub fn read_parameters(path: &Path) -> Result<Parameters> {
    let name = path.display().to_string();
    match path.extension().and_then(|e| e.to_str()) {
        Some("npy") => {
            let (values, offsets) = npy::read_parameters(path)?;
            Parameters::new(values, offsets).map_err(|e| prefix_any(&name, e))
        }
        Some("json") => {
            let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
            let lists = json::parse_parameters(&text).map_err(|e| prefix(&name, e))?;
            Parameters::from_lists(&lists).map_err(|e| prefix_any(&name, e))
        }
        other => Err(Error::Invalid(format!(
            "{name}: unknown parameter format {:?} (expected .json or .npy)",
            other.unwrap_or("")
        ))),
    }
}

/// `PATH.suffix.npy` beside `PATH.npy`: the sibling files of NPY input and output.
pub fn npy_sibling(path: &Path, suffix: &str) -> PathBuf {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!("{stem}.{suffix}.npy"))
}

/// The files that reading `path` (INPUT of [`read_input`] or PARAMS of [`read_parameters`];
/// `-` is standard input) opens: the file, and for NPY its `.offsets.npy` sibling.
pub fn files_read(path: &Path) -> Vec<PathBuf> {
    if path == Path::new("-") {
        return Vec::new();
    }
    let mut files = vec![path.to_path_buf()];
    if path.extension().is_some_and(|e| e == "npy") {
        files.push(npy_sibling(path, "offsets"));
    }
    files
}

/// The files that [`write_samples`] writes for `path` in `format`: the file, and for NPY
/// its siblings (`.offsets.npy`; `.t.npy` unless sampled per segment; the derivatives').
pub fn files_written(
    path: &Path,
    format: Format,
    sampling: &Sampling,
    derivatives: Derivatives,
) -> Vec<PathBuf> {
    let mut files = vec![path.to_path_buf()];
    if format == Format::Npy {
        files.push(npy_sibling(path, "offsets"));
        if !matches!(sampling, Sampling::PerSegment(_)) {
            files.push(npy_sibling(path, "t"));
        }
        if derivatives.first() {
            files.push(npy_sibling(path, "derivatives"));
        }
        if derivatives.second() {
            files.push(npy_sibling(path, "second_derivatives"));
        }
    }
    files
}

/// Refuses a run that would write over a file it reads: each of `written` that exists is
/// compared with each of `read` by device and inode, links followed, so that another name
/// for an input (a link, `./a.json`, `/dev/stdout` redirected to it) is caught too.
/// Called before anything is written.
#[cfg(unix)]
pub fn refuse_overwriting_inputs(read: &[PathBuf], written: &[PathBuf]) -> Result<()> {
    use std::os::unix::fs::MetadataExt;
    let id = |p: &Path| std::fs::metadata(p).ok().map(|m| (m.dev(), m.ino()));
    let inputs: Vec<(&PathBuf, (u64, u64))> =
        read.iter().filter_map(|p| Some((p, id(p)?))).collect();
    for out in written {
        let Some(o) = id(out) else { continue };
        if let Some((input, _)) = inputs.iter().find(|(_, i)| *i == o) {
            return Err(Error::Invalid(format!(
                "{}: this output is the input {}; write it elsewhere",
                out.display(),
                input.display()
            )));
        }
    }
    Ok(())
}

/// Elsewhere outputs are compared with inputs by name.
#[cfg(not(unix))]
pub fn refuse_overwriting_inputs(read: &[PathBuf], written: &[PathBuf]) -> Result<()> {
    let name = |p: &Path| std::fs::canonicalize(p).ok();
    for out in written {
        let Some(o) = name(out) else { continue };
        if let Some(input) = read.iter().find(|p| name(p).as_ref() == Some(&o)) {
            return Err(Error::Invalid(format!(
                "{}: this output is the input {}; write it elsewhere",
                out.display(),
                input.display()
            )));
        }
    }
    Ok(())
}

/// Puts the file name in front of an invalid-input message.
fn prefix_any(name: &str, e: Error) -> Error {
    match e {
        Error::Invalid(m) => Error::Invalid(format!("{name}: {m}")),
        e => e,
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
    /// The exact cubic Bézier segments of each spline as an SVG `<path>` (no samples).
    Svg,
}

impl Format {
    /// The format a file name asks for by its extension (`.json`, `.npy`), else CSV.
    pub fn from_path(path: &Path) -> Self {
        match path.extension().and_then(|e| e.to_str()) {
            Some("json") => Format::Json,
            Some("npy") => Format::Npy,
            Some("svg") => Format::Svg,
            _ => Format::Csv,
        }
    }
}

/// One output format: a [`Sink`] for the samples that, once every chunk is in, finishes
/// its text and hands back the sibling files it wrote, for committing with the main one.
trait Writer<T>: Sink<T> {
    fn finish(self: Box<Self>) -> Result<Vec<AtomicFile>>;
}

/// Writes evaluated samples in `format` to `path` (atomically: all files appear complete
/// or none does) or, without a path, to standard output. `evaluate` runs an evaluator that
/// streams its results into the sink it is given; every format is written chunk by chunk,
/// so memory stays bounded by the chunk size (JSON holds back at most the one spline that
/// straddles two chunks). Returns the number of samples written.
pub fn write_samples<T: Value>(
    path: Option<&Path>,
    format: Format,
    curves: &Curves,
    evaluate: impl FnOnce(&mut dyn Sink<T>) -> Result<()>,
) -> Result<usize> {
    if format == Format::Svg {
        return Err(Error::Invalid(
            "svg output has no samples: write it with write_svg".into(),
        ));
    }
    let name = path.map_or(PathBuf::from("standard output"), Path::to_path_buf);
    let mut main = path.map(AtomicFile::create).transpose()?;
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
    let total;
    let siblings = {
        let mut writer: Box<dyn Writer<T> + '_> = match format {
            Format::Csv => Box::new(csv::Writer::new(&mut *out, name.clone(), curves)),
            Format::Json => Box::new(json::Writer::new(&mut *out, name.clone(), curves)),
            Format::Npy => Box::new(npy::Writer::new(&mut *out, path.expect("npy has a path"))),
            Format::Svg => unreachable!("refused above"),
        };
        let mut counted = Counted {
            inner: &mut *writer,
            total: 0,
        };
        evaluate(&mut counted)?;
        total = counted.total;
        writer.finish()?
    };
    out.flush().map_err(|e| Error::io(&name, e))?;
    main.into_iter()
        .chain(siblings)
        .try_for_each(AtomicFile::commit)?;
    Ok(total)
}

/// Writes `curves` as SVG (see [`svg`]) to `path`, atomically, or to standard output.
/// SVG draws x and y: splines of one coordinate are refused.
pub fn write_svg(path: Option<&Path>, curves: &Curves) -> Result<()> {
    if curves.dim() < 2 {
        return Err(Error::Invalid(
            "svg output draws x and y: these splines have 1 coordinate (it takes 2 to 4)".into(),
        ));
    }
    match path {
        Some(path) => {
            let mut file = AtomicFile::create(path)?;
            svg::write(file.writer(), curves).map_err(|e| Error::io(path, e))?;
            file.commit()
        }
        None => {
            let stdout = std::io::stdout();
            let mut out = std::io::BufWriter::new(stdout.lock());
            let name = Path::new("standard output");
            svg::write(&mut out, curves).map_err(|e| Error::io(name, e))?;
            out.flush().map_err(|e| Error::io(name, e))
        }
    }
}

/// Passes everything on, noting the total from the layout.
struct Counted<'a, T> {
    inner: &'a mut dyn Writer<T>,
    total: usize,
}

impl<T> Sink<T> for Counted<'_, T> {
    fn begin(&mut self, layout: &Layout) -> Result<()> {
        self.total = layout.len();
        self.inner.begin(layout)
    }

    fn chunk(&mut self, chunk: &ChunkOut<'_, T>) -> Result<()> {
        self.inner.chunk(chunk)
    }
}

/// Coordinate names for CSV headers.
pub(crate) const AXES: [&str; 4] = ["x", "y", "z", "w"];
