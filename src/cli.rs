//! The subcommands: `eval`, `check`, `bench`, `info`, `demo` (DESIGN.md §3).

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use clap::{Parser, Subcommand, ValueEnum};

use crate::batch::End;
use crate::check::{F32_TOLERANCE, Report};
use crate::curves::Curves;
use crate::error::{Error, Result};
use crate::gpu::Gpu;
use crate::io::{Defaults, Format};
use crate::knots::Knots;
use crate::samples::Samples;

/// Evaluate millions of cubic splines at once on the GPU, checked against an f64 CPU reference.
#[derive(Debug, Parser)]
#[command(name = "hermite", version, about)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Solve and sample the splines of INPUT (.json, .csv, or - for standard input).
    Eval(EvalArgs),
    /// Compare the GPU with the f64 CPU reference on a random batch; exit 1 on mismatch.
    Check {
        /// Splines in the batch (split over dimensions 1 to 4).
        #[arg(long, default_value_t = 10_000)]
        splines: usize,
        /// Seed of the random batch.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Samples per segment.
        #[arg(long, default_value_t = 16)]
        samples: u32,
    },
    /// Measure solve, upload, kernel, readback and end-to-end against this machine's ceilings.
    Bench(crate::bench::Options),
    /// List the adapters, the one chosen, its limits and features.
    Info,
    /// Solve the seed's five-point example and a large generated batch, end to end.
    Demo,
}

#[derive(Debug, clap::Args)]
struct EvalArgs {
    /// Input file: .json or .csv, or - for standard input.
    input: String,
    /// Output file (standard output when absent; required for npy).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Samples per segment (S): a spline of m segments gives m·S + 1 samples.
    #[arg(long, default_value_t = 16)]
    samples: u32,
    /// Where to evaluate: auto prefers a GPU and falls back to the CPU.
    #[arg(long, value_enum, default_value_t = BackendChoice::Auto)]
    backend: BackendChoice,
    /// Output format (default: from the output's extension, else csv).
    #[arg(long, value_enum)]
    format: Option<Format>,
    /// Also write first derivatives.
    #[arg(long)]
    derivatives: bool,
    /// End condition for splines that give none (all CSV splines).
    #[arg(long, default_value = "natural")]
    end: String,
    /// Knot spacing for splines that give none: uniform, chordal or centripetal.
    #[arg(long, default_value = "uniform")]
    knots: String,
}

/// Outputs at least this large show progress on a terminal.
const PROGRESS_SAMPLES: usize = 5_000_000;

/// Samples per piece when the CPU streams to a file.
const CPU_CHUNK_SAMPLES: usize = 1 << 22;

/// `--backend`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum BackendChoice {
    /// A GPU if there is one (hardware first, then software), else the CPU.
    Auto,
    /// The GPU; an error when there is no adapter.
    Gpu,
    /// The fast f32 CPU path.
    Cpu,
}

/// Runs a parsed command line; errors are printed as one line on standard error.
pub fn run(cli: Cli) -> ExitCode {
    let result = match cli.command {
        Command::Eval(args) => eval(&args),
        Command::Check {
            splines,
            seed,
            samples,
        } => check(splines, seed, samples),
        Command::Bench(options) => crate::bench::run(&options),
        Command::Info => info(),
        Command::Demo => demo(),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("hermite: {e}");
            ExitCode::from(2)
        }
    }
}

/// The evaluator a `--backend` choice resolves to.
pub enum Backend {
    /// The GPU.
    Gpu(Box<Gpu>),
    /// The fast f32 CPU path.
    Cpu,
}

impl Backend {
    /// Opens the backend; `auto` falls back to the CPU with a one-line notice.
    pub fn open(choice: BackendChoice) -> Result<Self> {
        match choice {
            BackendChoice::Cpu => Ok(Backend::Cpu),
            BackendChoice::Gpu => Ok(Backend::Gpu(Box::new(Gpu::new()?))),
            BackendChoice::Auto => match Gpu::new() {
                Ok(gpu) => Ok(Backend::Gpu(Box::new(gpu))),
                Err(e) => {
                    eprintln!("hermite: no GPU ({e}); evaluating on the CPU");
                    Ok(Backend::Cpu)
                }
            },
        }
    }

    /// What evaluates: the adapter, or "cpu".
    pub fn describe(&self) -> String {
        match self {
            Backend::Gpu(gpu) => gpu.describe(),
            Backend::Cpu => "cpu".into(),
        }
    }

    /// Samples `curves`, handing the results to `sink` chunk by chunk, in order.
    pub fn evaluate_chunks(
        &self,
        curves: &Curves,
        samples_per_segment: u32,
        derivatives: bool,
        sink: impl FnMut(crate::samples::ChunkOut<'_>) -> Result<()>,
    ) -> Result<()> {
        match self {
            Backend::Gpu(gpu) => gpu
                .evaluate_chunks(
                    curves,
                    samples_per_segment,
                    derivatives,
                    crate::gpu::Kernel::Eval,
                    sink,
                )
                .map(|_| ()),
            Backend::Cpu => crate::cpu::evaluate_chunks(
                curves,
                samples_per_segment,
                derivatives,
                CPU_CHUNK_SAMPLES,
                sink,
            ),
        }
    }

    /// Samples `curves`.
    pub fn evaluate(
        &self,
        curves: &Curves,
        samples_per_segment: u32,
        derivatives: bool,
    ) -> Result<Samples> {
        match self {
            Backend::Gpu(gpu) => gpu.evaluate(curves, samples_per_segment, derivatives),
            Backend::Cpu => crate::cpu::evaluate(curves, samples_per_segment, derivatives),
        }
    }
}

fn eval(args: &EvalArgs) -> Result<ExitCode> {
    let format = match (args.format, &args.output) {
        (Some(format), _) => format,
        (None, Some(path)) => match path.extension().and_then(|e| e.to_str()) {
            Some("json") => Format::Json,
            Some("npy") => Format::Npy,
            _ => Format::Csv,
        },
        (None, None) => Format::Csv,
    };
    let defaults = Defaults {
        end: End::from_name(&args.end).map_err(|p| Error::Invalid(format!("--end: {p}")))?,
        knots: Knots::from_name(&args.knots)
            .map_err(|p| Error::Invalid(format!("--knots: {p}")))?,
    };
    let started = Instant::now();
    let batch = crate::io::read_input(&args.input, &defaults)?;
    let curves = crate::solve(batch);
    let backend = Backend::open(args.backend)?;
    let (per, derivatives) = (args.samples, args.derivatives);
    // Progress on standard error, chunk by chunk, when someone is watching a long run.
    let total = crate::samples::sample_offsets(&curves, per)?[curves.len()];
    let watch = std::io::stderr().is_terminal() && total >= PROGRESS_SAMPLES;
    let written = crate::io::write_samples(
        args.output.as_deref(),
        format,
        &curves,
        per,
        derivatives,
        |sink| {
            backend.evaluate_chunks(&curves, per, derivatives, |chunk| {
                let end = chunk.samples.end;
                sink(chunk)?;
                if watch {
                    eprint!(
                        "\rhermite: {end} / {total} samples ({:.0} %)",
                        100.0 * end as f64 / total as f64
                    );
                }
                Ok(())
            })
        },
    )?;
    if watch {
        eprintln!();
    }
    if let Some(path) = &args.output {
        eprintln!(
            "hermite: {written} samples of {} splines on {} in {:.3} s -> {}",
            curves.len(),
            backend.describe(),
            started.elapsed().as_secs_f64(),
            path.display()
        );
    }
    Ok(ExitCode::SUCCESS)
}

fn print_report(report: &Report) {
    println!("adapter: {}", report.adapter);
    for (i, c) in report.dims.iter().enumerate() {
        println!(
            "dim {}: {} samples, max abs error {:.3e}, max relative error {:.3e}, {} outside tolerance",
            i + 1,
            c.samples,
            c.max_abs,
            c.max_rel,
            c.failures
        );
    }
    let t = &report.total;
    println!(
        "total: {} samples, max abs error {:.3e}, max relative error {:.3e} (tolerance {F32_TOLERANCE:.0e}), worst spline {}",
        t.samples, t.max_abs, t.max_rel, t.worst_spline
    );
}

fn check(splines: usize, seed: u64, samples: u32) -> Result<ExitCode> {
    let gpu = Gpu::new()?;
    let started = Instant::now();
    let report = crate::check::check(&gpu.describe(), splines, seed, samples, |c| {
        gpu.evaluate(c, samples, true)
    })?;
    print_report(&report);
    println!("time: {:.2} s", started.elapsed().as_secs_f64());
    if report.total.passed() {
        println!("check passed");
        Ok(ExitCode::SUCCESS)
    } else {
        println!(
            "check FAILED: {} samples outside tolerance",
            report.total.failures
        );
        Ok(ExitCode::from(1))
    }
}

fn info() -> Result<ExitCode> {
    let (adapters, chosen) = crate::gpu::adapters();
    if adapters.is_empty() {
        println!(
            "no adapters found (WGPU_BACKEND={:?})",
            std::env::var("WGPU_BACKEND").ok()
        );
        println!(
            "install a Vulkan driver; for a software one: apt-get install mesa-vulkan-drivers"
        );
        return Ok(ExitCode::SUCCESS);
    }
    for (i, a) in adapters.iter().enumerate() {
        let mark = if Some(i) == chosen { "*" } else { " " };
        println!(
            "{mark} {} ({:?}, {:?}, driver {} {})",
            a.name, a.backend, a.device_type, a.driver, a.driver_info
        );
    }
    let gpu = Gpu::new()?;
    let l = gpu.limits();
    println!("chosen: {}", gpu.describe());
    println!(
        "  max_storage_buffer_binding_size: {}",
        l.max_storage_buffer_binding_size
    );
    println!("  max_buffer_size: {}", l.max_buffer_size);
    println!(
        "  max_compute_workgroups_per_dimension: {}",
        l.max_compute_workgroups_per_dimension
    );
    println!(
        "  max_compute_invocations_per_workgroup: {}",
        l.max_compute_invocations_per_workgroup
    );
    println!(
        "  max_compute_workgroup_storage_size: {}",
        l.max_compute_workgroup_storage_size
    );
    println!("  features: {:?}", gpu.device.features());
    println!(
        "  storage buffers mapped directly: {}",
        gpu.mappable_storage
    );
    Ok(ExitCode::SUCCESS)
}

fn demo() -> Result<ExitCode> {
    println!("1. The seed example: five points, natural end, uniform knots");
    let mut batch = crate::Batch::new(2)?;
    batch.push(
        &[0.0, 0.0, 1.0, 2.0, 3.0, 3.0, 6.0, 3.0, 8.0, 0.0],
        End::Natural,
        &Knots::Uniform,
    )?;
    let seed = crate::solve(batch);
    for (i, m) in seed.slopes(0).chunks(2).enumerate() {
        println!("   D_{i} = ({:.6}, {:.6})", m[0], m[1]);
    }
    for x in [0.5, 1.5, 2.5, 3.5] {
        let e = seed.eval(0, x);
        println!("   p({x}) = ({:.6}, {:.6})", e.value[0], e.value[1]);
    }
    let backend = Backend::open(BackendChoice::Auto)?;
    let (splines, points, per) = (20_000, 16, 32);
    println!(
        "2. A generated batch: {splines} natural splines x {points} points, {per} samples per segment, on {}",
        backend.describe()
    );
    let t = Instant::now();
    let batch = crate::random::uniform(2, splines, points, 7);
    let generated = t.elapsed();
    let t = Instant::now();
    let curves = crate::solve(batch);
    let solved = t.elapsed();
    let t = Instant::now();
    let samples = backend.evaluate(&curves, per, true)?;
    let first = t.elapsed();
    let t = Instant::now();
    let samples_again = backend.evaluate(&curves, per, true)?;
    let again = t.elapsed();
    if samples != samples_again {
        return Err(Error::Gpu(
            "two evaluations of the same batch differ".into(),
        ));
    }
    let t = Instant::now();
    let c = crate::check::compare(&curves, per, &samples)?;
    println!(
        "   generated in {:.1} ms, solved in {:.1} ms; {} samples with derivatives evaluated into fresh memory in {:.1} ms \
         ({:.0} M samples/s; the first call, which builds the pipeline, took {:.1} ms)",
        generated.as_secs_f64() * 1e3,
        solved.as_secs_f64() * 1e3,
        samples.len(),
        again.as_secs_f64() * 1e3,
        samples.len() as f64 / again.as_secs_f64() / 1e6,
        first.as_secs_f64() * 1e3,
    );
    println!(
        "   verified against the f64 CPU reference in {:.1} ms: max relative error {:.2e} (tolerance {F32_TOLERANCE:.0e}), {} outside",
        t.elapsed().as_secs_f64() * 1e3,
        c.max_rel,
        c.failures
    );
    Ok(if c.passed() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
