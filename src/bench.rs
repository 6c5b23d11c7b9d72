//! `hermite bench`: timings of every phase against ceilings measured in the same run.

use std::process::ExitCode;

use crate::error::Result;

/// Options of `hermite bench`.
#[derive(Debug, clap::Args)]
pub struct Options {
    /// Splines in the batch.
    #[arg(long, default_value_t = 100_000)]
    pub splines: usize,
}

/// Runs the benchmark.
pub fn run(_options: &Options) -> Result<ExitCode> {
    Ok(ExitCode::SUCCESS)
}
