//! `hermite lengths`: the arc length of every spline of INPUT, in f64.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use hermite::Parameters;
use hermite::io::{AtomicFile, Defaults, Format};
use hermite::{Curves, End, Error, Knots, Result};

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

/// Refuses a `--spacing` that is not positive and finite.
pub fn validate_spacing(spacing: f64) -> Result<()> {
    if spacing > 0.0 && spacing.is_finite() {
        Ok(())
    } else {
        Err(Error::Invalid(format!(
            "--spacing must be positive and finite, not {}",
            hermite::testing::shortest(spacing)
        )))
    }
}

/// The knot parameters at arc length 0, D, 2D, ... (short of the spline's length) and the
/// final knot, for every spline: `--spacing D` evaluates at them as `--at` does. The
/// samples are counted from the lengths first, and a count whose parameters would not fit
/// in the memory that is free is refused before any is placed.
pub fn spacing_parameters(curves: &Curves, spacing: f64) -> Result<Parameters> {
    use rayon::prelude::*;
    validate_spacing(spacing)?;
    let segments: Vec<Vec<f64>> = (0..curves.len())
        .into_par_iter()
        .map(|s| curves.segment_lengths(s))
        .collect();
    // The start, the steps below the length, the end: ceil(L / D) + 1 (two at least).
    let count = |length: f64| (length / spacing).ceil().max(1.0) + 1.0;
    let total: f64 = segments.iter().map(|l| count(l.iter().sum())).sum();
    let bytes = if total < u128::MAX as f64 {
        (total * 8.0) as u128
    } else {
        u128::MAX
    };
    hermite::testing::ensure_fits(
        &format!(
            "--spacing {}: {} samples",
            hermite::testing::shortest(spacing),
            hermite::testing::shortest(total)
        ),
        bytes,
    )?;
    let lists: Vec<Vec<f64>> = segments
        .par_iter()
        .enumerate()
        .map(|(s, lengths)| {
            let length: f64 = lengths.iter().sum();
            let x = curves.knots(s);
            // A step within 1e-9 D of the end is the end (the length's own rounding).
            let steps: Vec<f64> = (1..)
                .map(|j| j as f64 * spacing)
                .take_while(|&l| length - l > 1e-9 * spacing)
                .collect();
            let mut t = Vec::with_capacity(steps.len() + 2);
            t.push(x[0]);
            t.extend(curves.parameters_at_lengths(s, &steps, lengths));
            t.push(x[x.len() - 1]);
            t
        })
        .collect();
    Parameters::from_lists(&lists)
}
