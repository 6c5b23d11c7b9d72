//! The options of `hermite bench`.

use std::path::PathBuf;

use hermite::gpu::{Shape, Transfer};
use hermite::{Error, Result};

/// Options of `hermite bench`.
#[derive(Debug, Clone, clap::Args)]
pub struct Options {
    /// Splines in the batch.
    #[arg(long, default_value_t = 100_000)]
    pub splines: usize,
    /// Points per spline.
    #[arg(long, default_value_t = 16)]
    pub points: usize,
    /// Samples per segment.
    #[arg(long, default_value_t = 32)]
    pub samples: u32,
    /// Coordinates per point (1 to 4).
    #[arg(long, default_value_t = 2)]
    pub dim: usize,
    /// Which backends to measure.
    #[arg(long, value_enum, default_value_t = Backends::Both)]
    pub backend: Backends,
    /// Runs per figure (the median is reported).
    #[arg(long, default_value_t = 5)]
    pub runs: usize,
    /// One JSON object per backend instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Sweep total samples from 1e5 to 1e9, streaming chunk by chunk (bounded memory).
    #[arg(long)]
    pub sweep: bool,
    /// GPU chunk size in MiB of output (default: the adapter's binding limit).
    #[arg(long, value_name = "MIB")]
    pub chunk_mib: Option<u64>,
    /// Sample within this tolerance instead of --samples: reports points per segment and
    /// output points/s (placement included) against the store ceiling, and against the
    /// same backend at --samples per segment in the same runs.
    #[arg(long, value_name = "T", allow_negative_numbers = true)]
    pub tolerance: Option<f64>,
    /// Sample every spline D apart along its curve instead of --samples (as `eval --spacing
    /// D`): reports the placement (on the CPU, for both backends) and samples/s end to end
    /// against the store ceiling, and against the same backend at --samples per segment in
    /// the same runs.
    #[arg(long, value_name = "D", allow_negative_numbers = true,
          conflicts_with_all = ["tolerance", "sweep", "render"])]
    pub spacing: Option<f64>,
    /// Compare with BASELINE, the output of an earlier `hermite bench --json`: run its
    /// configuration, report each ratio to its ceiling against the baseline's, and exit 1
    /// when one falls by more than the margin.
    #[arg(long, value_name = "BASELINE", conflicts_with_all = [
        "splines", "points", "samples", "dim", "backend", "runs", "chunk_mib", "tolerance",
        "spacing", "sweep", "render"])]
    pub compare: Option<PathBuf>,
    /// With --compare: the fall of a ratio that counts as a regression (0.1: 10 %), widened
    /// to three times the runs' combined spread when that is larger, and at most 35 %.
    #[arg(long, default_value_t = 0.1, requires = "compare")]
    pub margin: f64,
    /// Time drawing the batch instead: a frame from device-resident samples (evaluate +
    /// draw + readback) against evaluating on the CPU and uploading a vertex buffer, against
    /// tiny-skia drawing the exact Béziers with rayon, and `hermite render` end to end.
    #[arg(long, conflicts_with_all = ["sweep", "tolerance", "backend"])]
    pub render: bool,
    /// With --render: the picture's size in pixels.
    #[arg(long, value_name = "WxH", default_value = "1024x1024",
          value_parser = crate::cli::render::parse_size, requires = "render")]
    pub size: [u32; 2],
    /// The kernel shape and memory path (from a baseline; else the environment's).
    #[arg(skip)]
    pub shape: Option<Shape>,
    #[arg(skip)]
    pub transfer: Option<Transfer>,
}

/// `--backend` of `hermite bench`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Backends {
    /// The GPU only.
    Gpu,
    /// The CPU only.
    Cpu,
    /// Both, side by side.
    Both,
}

/// Refuses sizes the benchmark cannot run.
pub(super) fn validate(o: &Options) -> Result<()> {
    if o.points < 2 || o.samples == 0 || o.splines == 0 || !(1..=4).contains(&o.dim) {
        return Err(Error::Invalid(
            "bench needs --points >= 2, --samples >= 1, --splines >= 1 and --dim 1 to 4".into(),
        ));
    }
    Ok(())
}
