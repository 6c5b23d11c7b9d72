//! `hermite bench`: every phase timed against ceilings measured in the same run — a plain
//! CPU store loop writing the same output (memory-write ceiling) and, for the GPU, the
//! `store_only` kernel writing the same output with the same dispatch shape.
//!
//! The files, each using only those before it: `options.rs` ← `measure.rs` (medians,
//! ratios, ceilings) ← `figures.rs` (the default mode, and what `--compare` runs) ←
//! `tolerance.rs`, `spacing.rs`, `sweep.rs`, `render.rs`, `compare.rs` (one file per mode)
//! ← this file, which chooses the mode.

mod compare;
mod figures;
mod measure;
mod options;
mod render;
mod spacing;
mod sweep;
mod tolerance;

use std::process::ExitCode;

use hermite::Result;

use compare::compare;
use figures::{measure, print};
use render::render;
use spacing::spacing;
use sweep::sweep;
use tolerance::tolerance;

pub use options::Options;

/// Runs the benchmark.
pub fn run(o: &Options) -> Result<ExitCode> {
    if let Some(baseline) = &o.compare {
        return compare(baseline, o);
    }
    options::validate(o)?;
    if o.sweep {
        return sweep(o);
    }
    if o.render {
        return render(o);
    }
    if let Some(t) = o.tolerance {
        return tolerance(o, t);
    }
    if let Some(d) = o.spacing {
        return spacing(o, d);
    }
    print(o.json, &measure(o)?);
    Ok(ExitCode::SUCCESS)
}
