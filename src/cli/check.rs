//! `hermite check`: the GPU against the f64 CPU reference on random batches covering every
//! end condition × knot spacing × dimension (the run is `hermite::testing::check`'s), as
//! prose or as one JSON object per adapter.

use std::process::ExitCode;
use std::time::Instant;

use indicatif::ProgressBar;

use hermite::gpu::{Gpu, GpuOptions};
use hermite::testing::check::{Plan, Progress, Report, run_on};
use hermite::{Error, Result};

/// Options of `hermite check`.
#[derive(Debug, Clone, clap::Args)]
pub struct Options {
    /// Splines in the batch (split over dimensions 1 to 4).
    #[arg(long, default_value_t = 10_000)]
    pub splines: usize,
    /// Seed of the random batch.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Samples per segment.
    #[arg(long, default_value_t = 16)]
    pub samples: u32,
    /// Also sample every batch within this tolerance and verify, in f64 on the CPU, that
    /// every polyline stays within it of its curve.
    #[arg(long, value_name = "T", allow_negative_numbers = true)]
    pub tolerance: Option<f64>,
    /// Also sample every batch D apart along its curves (as `eval --spacing D`) and verify
    /// the gaps: D to 1e-9 D at the parameters the CPU finds (f64), to 1e-5 D between the
    /// device's samples, the last at most D.
    #[arg(long, value_name = "D", allow_negative_numbers = true)]
    pub spacing: Option<f64>,
    /// One JSON object per adapter on standard output instead of prose.
    #[arg(long)]
    pub json: bool,
    /// Check every adapter found (WGPU_BACKEND and WGPU_ADAPTER_NAME still narrow the
    /// search), not only the chosen one; fail if any fails.
    #[arg(long)]
    pub all_adapters: bool,
}

impl Options {
    fn plan(&self) -> Plan {
        Plan {
            splines: self.splines,
            seed: self.seed,
            samples: self.samples,
            tolerance: self.tolerance,
            spacing: self.spacing,
        }
    }
}

/// The check's progress on standard error, and its prose on standard output unless `quiet`.
struct Shown {
    bar: ProgressBar,
    quiet: bool,
}

impl Progress for Shown {
    fn pass(&mut self, what: &str) {
        self.bar.set_message(what.to_string());
    }
    fn advance(&mut self, splines: usize) {
        self.bar.inc(splines as u64);
    }
    fn say(&mut self, line: &str) {
        if !self.quiet {
            self.bar.suspend(|| println!("{line}"));
        }
    }
}

/// `hermite check`: exit 0 when every adapter checked passes, 1 when one fails, 2 when one
/// could not be checked (its object says why).
pub fn check(o: &Options) -> Result<ExitCode> {
    let plan = o.plan();
    plan.validate()?;
    let options = GpuOptions::from_env()?;
    let gpus = if o.all_adapters {
        let each = Gpu::open_each(&options);
        if each.is_empty() {
            return Err(Gpu::with_options(&options)
                .err()
                .unwrap_or_else(|| Error::gpu("no adapter found")));
        }
        each
    } else {
        let gpu = Gpu::with_options(&options)?;
        vec![(gpu.info().clone(), Ok(gpu))]
    };
    let (mut failed, mut broken) = (false, false);
    for (info, gpu) in gpus {
        let started = Instant::now();
        let mut report = Report::new(&info, &plan);
        let result = gpu.and_then(|gpu| {
            let bar = super::progress::bar(plan.work() as u64, "spline checks", true);
            let mut shown = Shown { bar, quiet: o.json };
            let result = run_on(&gpu, &plan, &mut report, &mut shown);
            shown.bar.finish_and_clear();
            result
        });
        report.seconds = started.elapsed().as_secs_f64();
        if let Err(e) = result {
            if !o.all_adapters {
                return Err(e);
            }
            report.passed = false;
            report.error = Some(e.to_string());
            broken = true;
        }
        failed |= !report.passed;
        if o.json {
            println!(
                "{}",
                serde_json::to_string(&report).expect("report serialises")
            );
        } else if let Some(e) = &report.error {
            println!("{}: check could not run: {e}", info.name);
        } else {
            println!("time: {:.2} s", report.seconds);
            if report.passed {
                println!("check passed");
            } else {
                println!(
                    "check FAILED: {} samples outside tolerance{}{}",
                    report.errors.outside,
                    if report.polyline.as_ref().is_none_or(|p| p.within) {
                        ""
                    } else {
                        ", a polyline farther from its curve than the tolerance"
                    },
                    if report.spacing.as_ref().is_none_or(|s| s.within) {
                        ""
                    } else {
                        ", samples not D apart along their curve"
                    }
                );
            }
        }
    }
    Ok(ExitCode::from(if broken {
        2
    } else if failed {
        1
    } else {
        0
    }))
}
