//! `hermite lengths`: the arc length of every spline of INPUT, in f64.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use hermite::io::{AtomicFile, Defaults, Format};
use hermite::{End, Error, Knots, Result};

#[derive(Debug, clap::Args)]
pub struct Options {
    /// Input file: .json, .csv or .npy (with IN.offsets.npy), or - for standard input.
    input: String,
    /// Output file: .npy (float64), .json ({"lengths": [...]}) or else CSV (`spline,length`);
    /// CSV on standard output when absent.
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// End condition for splines that give none (all CSV and NPY splines), as for eval.
    #[arg(long, default_value = "natural")]
    end: String,
    /// Knot spacing for splines that give none: uniform, chordal or centripetal.
    #[arg(long, default_value = "uniform")]
    knots: String,
}

pub fn run(options: &Options) -> Result<ExitCode> {
    let defaults = Defaults {
        end: End::parse(&options.end).map_err(|p| Error::Invalid(format!("--end: {p}")))?,
        knots: Knots::from_name(&options.knots)
            .map_err(|p| Error::Invalid(format!("--knots: {p}")))?,
    };
    let format = options
        .output
        .as_deref()
        .map_or(Format::Csv, Format::from_path);
    if format == Format::Svg {
        return Err(Error::Invalid(
            "lengths are written as .npy, .json or CSV, not svg".into(),
        ));
    }
    if let Some(out) = &options.output {
        let read = hermite::io::files_read(Path::new(&options.input));
        hermite::io::refuse_overwriting_inputs(&read, std::slice::from_ref(out))?;
    }
    let curves = hermite::solve(hermite::io::read_input(&options.input, &defaults)?);
    let lengths = curves.lengths();
    match &options.output {
        Some(path) => {
            let mut file = AtomicFile::create(path)?;
            write(file.writer(), format, &lengths).map_err(|e| Error::io(path, e))?;
            file.commit()?;
        }
        None => {
            let mut out = std::io::BufWriter::new(std::io::stdout().lock());
            write(&mut out, format, &lengths)
                .and_then(|()| out.flush())
                .map_err(|e| Error::io("standard output", e))?;
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn write(out: &mut dyn Write, format: Format, lengths: &[f64]) -> std::io::Result<()> {
    match format {
        Format::Npy => hermite::io::npy::write_f64(out, lengths),
        Format::Json => {
            serde_json::to_writer(&mut *out, &serde_json::json!({ "lengths": lengths }))?;
            writeln!(out)
        }
        _ => {
            writeln!(out, "spline,length")?;
            for (s, l) in lengths.iter().enumerate() {
                writeln!(out, "{s},{}", hermite::testing::shortest(*l))?;
            }
            Ok(())
        }
    }
}
