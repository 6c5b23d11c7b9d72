//! The subcommands: `eval`, `lengths`, `render`, `check`, `bench`, `info`, `demo` (DESIGN.md §3). Everything
//! that prints, reads the environment or parses arguments lives here, in the binary.

mod bench;
mod check;
mod lengths;
mod progress;
mod render;
mod report;

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use clap::{Parser, Subcommand, ValueEnum};

use hermite::Extrapolate;
use hermite::check::F32_TOLERANCE;
use hermite::gpu::{Gpu, GpuOptions};
use hermite::io::{Defaults, Format};
use hermite::testing::{random, skia, spacing};
use hermite::{Curves, Derivatives, End, Error, Knots, Result, Samples, Sampling, Sink};

/// Evaluate millions of cubic splines at once on the GPU, checked against an f64 CPU reference.
#[derive(Debug, Parser)]
#[command(name = "hermite", version, about)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
    /// No progress and no closing summary line on standard error (warnings and errors
    /// still print).
    #[arg(long, global = true)]
    quiet: bool,
    /// Progress on standard error: auto (when it is a terminal), always, or never.
    #[arg(long, global = true, value_enum, value_name = "WHEN", default_value_t = progress::When::Auto)]
    progress: progress::When,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Solve and sample the splines of INPUT (.json, .csv or .npy, or - for standard input).
    Eval(EvalArgs),
    /// Write the arc length of every spline of INPUT, in f64.
    Lengths(lengths::Options),
    /// Compare the GPU with the f64 CPU reference on a random batch, sampled per segment and
    /// at random parameters inside and outside the knots; exit 1 on mismatch.
    Check(check::Options),
    /// Draw the splines of INPUT into a PNG, on the GPU (or the CPU where there is none): a
    /// colour per spline, anti-aliased strokes, the batch's bounding box fitted with a 5 %
    /// margin.
    Render(render::Options),
    /// Measure solve, upload, kernel, readback and end-to-end against this machine's ceilings.
    Bench(bench::Options),
    /// List the adapters, what each offers, and which one is chosen and why.
    Info {
        /// One JSON object instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Solve the five-point example and a large generated batch, end to end, verified, and
    /// draw a picture of them in the temporary folder.
    Demo,
}

#[derive(Debug, clap::Args)]
struct EvalArgs {
    /// Input file: .json, .csv or .npy (with IN.offsets.npy), or - for standard input.
    input: String,
    /// Output file (standard output when absent; required for npy).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// Samples per segment (S, default 16): a spline of m segments gives m·S + 1 samples.
    #[arg(long)]
    samples: Option<u32>,
    /// Sample each segment as densely as its curvature needs for the polyline to stay within
    /// distance T (in the points' units) of the curve.
    #[arg(long, value_name = "T", allow_negative_numbers = true)]
    tolerance: Option<f64>,
    /// Evaluate at the parameters in PARAMS instead: JSON {"at": [[t, ...], ...]}, one list
    /// per spline, or PARAMS.npy (float64) with PARAMS.offsets.npy.
    #[arg(long, value_name = "PARAMS")]
    at: Option<PathBuf>,
    /// Evaluate at arc length 0, D, 2D, ... along each spline and at its end (the final
    /// knot), the parameters found on the CPU in f64 and written as for --at.
    #[arg(long, value_name = "D", allow_negative_numbers = true)]
    spacing: Option<f64>,
    /// With --at, outside an open spline's knots: extend (the end cubic continues), clamp
    /// (the end value) or nan. Periodic splines wrap.
    #[arg(long, value_enum)]
    extrapolate: Option<ExtrapolateArg>,
    /// The output's numbers: f32 (what the evaluators compute), or f64 (the CPU's f64
    /// reference: NPY float64, CSV and JSON with round-trip digits).
    #[arg(long, value_enum, default_value_t = Precision::F32)]
    precision: Precision,
    /// Where to evaluate: auto prefers a GPU and falls back to the CPU.
    #[arg(long, value_enum, default_value_t = BackendChoice::Auto)]
    backend: BackendChoice,
    /// Output format (default: from the output's extension, else csv).
    #[arg(long, value_enum)]
    format: Option<FormatArg>,
    /// Also write derivatives: first (`--derivatives` or `--derivatives 1`), or first and
    /// second (`--derivatives 2`).
    #[arg(long, value_name = "ORDER", num_args = 0..=1, default_missing_value = "1",
          value_parser = clap::value_parser!(u32).range(1..=2))]
    derivatives: Option<u32>,
    /// End condition for splines that give none (all CSV and NPY splines): a name, or a
    /// JSON pair such as '["not-a-knot", {"first": [1, 0]}]'.
    #[arg(long, default_value = "natural")]
    end: String,
    /// Knot spacing for splines that give none: uniform, chordal or centripetal.
    #[arg(long, default_value = "uniform")]
    knots: String,
}

/// `--format`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum FormatArg {
    /// `spline,segment,t,x,y,...` rows with a header.
    Csv,
    /// `{"splines": [{"t": [...], "points": [[...]], "derivatives": [[...]]}]}`.
    Json,
    /// OUT.npy (float32, samples x dim) with OUT.offsets.npy beside it.
    Npy,
    /// One SVG `<path>` per spline of its exact cubic Bézier segments (x and y; no samples).
    Svg,
}

/// `--precision`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Precision {
    /// Single precision, from the GPU kernels or the fast CPU path.
    F32,
    /// Double precision, from the f64 CPU reference.
    F64,
}

/// `--extrapolate`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum ExtrapolateArg {
    /// The end cubic continues, as SciPy's `extrapolate=True`.
    Extend,
    /// The spline's value (and derivatives) at its nearest end.
    Clamp,
    /// NaN.
    Nan,
}

/// `--backend`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum BackendChoice {
    /// A hardware GPU if there is one, else the CPU (a software adapter such as lavapipe
    /// runs on the same cores, more slowly than the CPU path).
    Auto,
    /// Any GPU adapter, software ones included; an error when there is none.
    Gpu,
    /// The fast f32 CPU path.
    Cpu,
}

/// Runs a parsed command line; errors are printed as one line on standard error.
pub fn run(cli: Cli) -> ExitCode {
    progress::configure(cli.progress, cli.quiet);
    let result = match cli.command {
        Command::Eval(args) => eval(&args),
        Command::Lengths(options) => lengths::run(&options),
        Command::Check(options) => check::check(&options),
        Command::Render(options) => render::run(&options),
        Command::Bench(options) => bench::run(&options),
        Command::Info { json } => report::info(json),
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

/// The GPU the command uses: the environment's options (`WGPU_BACKEND`,
/// `WGPU_ADAPTER_NAME`, `HERMITE_KERNEL`, `HERMITE_TRANSFER`), any adapter.
pub fn open_gpu() -> Result<Gpu> {
    Gpu::with_options(&GpuOptions::from_env()?)
}

/// The evaluator a `--backend` choice resolves to.
pub enum Backend {
    /// The GPU.
    Gpu(Box<Gpu>),
    /// The fast f32 CPU path.
    Cpu,
}

impl Backend {
    /// Opens the backend; `auto` takes a hardware GPU, else the CPU with a one-line notice.
    pub fn open(choice: BackendChoice) -> Result<Self> {
        match choice {
            BackendChoice::Cpu => Ok(Backend::Cpu),
            BackendChoice::Gpu => Ok(Backend::Gpu(Box::new(open_gpu()?))),
            BackendChoice::Auto => {
                let options = GpuOptions::from_env()?;
                let adapter = options.adapter().clone().with_hardware_only(true);
                let options = options.with_adapter(adapter);
                match Gpu::with_options(&options) {
                    Ok(gpu) => Ok(Backend::Gpu(Box::new(gpu))),
                    Err(Error::NoAdapter(_)) => {
                        eprintln!(
                            "hermite: no hardware GPU{}; evaluating on the CPU (--backend gpu \
                             takes software adapters too)",
                            options
                                .adapter()
                                .name
                                .as_ref()
                                .map(|n| format!(" matching WGPU_ADAPTER_NAME={n:?}"))
                                .unwrap_or_default()
                        );
                        Ok(Backend::Cpu)
                    }
                    Err(e) => {
                        eprintln!("hermite: no GPU ({e}); evaluating on the CPU");
                        Ok(Backend::Cpu)
                    }
                }
            }
        }
    }

    /// What evaluates: the adapter, or "cpu".
    pub fn describe(&self) -> String {
        match self {
            Backend::Gpu(gpu) => gpu.describe(),
            Backend::Cpu => "cpu".into(),
        }
    }

    /// Samples `curves`, streaming the results into `sink`.
    pub fn stream(
        &self,
        curves: &Curves,
        sampling: &Sampling,
        derivatives: Derivatives,
        sink: &mut (impl Sink + ?Sized),
    ) -> Result<()> {
        match self {
            Backend::Gpu(gpu) => gpu.stream(curves, sampling, derivatives, sink).map(|_| ()),
            Backend::Cpu => hermite::cpu::stream(curves, sampling, derivatives, sink),
        }
    }

    /// Samples `curves` into memory.
    pub fn evaluate(
        &self,
        curves: &Curves,
        sampling: &Sampling,
        derivatives: Derivatives,
    ) -> Result<Samples> {
        match self {
            Backend::Gpu(gpu) => gpu.evaluate(curves, sampling, derivatives),
            Backend::Cpu => hermite::cpu::evaluate(curves, sampling, derivatives),
        }
    }
}

fn eval(args: &EvalArgs) -> Result<ExitCode> {
    let format = match (args.format, &args.output) {
        (Some(FormatArg::Csv), _) => Format::Csv,
        (Some(FormatArg::Json), _) => Format::Json,
        (Some(FormatArg::Npy), _) => Format::Npy,
        (Some(FormatArg::Svg), _) => Format::Svg,
        (None, Some(path)) => Format::from_path(path),
        (None, None) => Format::Csv,
    };
    let defaults = Defaults {
        end: End::parse(&args.end).map_err(|p| Error::Invalid(format!("--end: {p}")))?,
        knots: Knots::from_name(&args.knots)
            .map_err(|p| Error::Invalid(format!("--knots: {p}")))?,
    };
    let given = [
        args.samples.is_some(),
        args.tolerance.is_some(),
        args.at.is_some(),
        args.spacing.is_some(),
    ];
    if given.iter().filter(|&&g| g).count() > 1 {
        return Err(Error::Invalid(
            "--samples, --tolerance, --at and --spacing exclude each other".into(),
        ));
    }
    if args.extrapolate.is_some() && args.at.is_none() {
        return Err(Error::Invalid("--extrapolate applies to --at only".into()));
    }
    if let Some(d) = args.spacing {
        spacing::validate(d)?;
    }
    // With --spacing the parameters are found once the curves are solved; until then an
    // empty list stands in, which writes the same files.
    let mut sampling = match (&args.at, args.tolerance) {
        (None, _) if args.spacing.is_some() => Sampling::at(
            hermite::Parameters::new(Vec::new(), vec![0])?,
            Extrapolate::Clamp,
        ),
        (None, Some(t)) => Sampling::Tolerance(t),
        (None, None) => Sampling::per_segment(args.samples.unwrap_or(16)),
        (Some(params), _) => {
            let extrapolate = match args.extrapolate.unwrap_or(ExtrapolateArg::Extend) {
                ExtrapolateArg::Extend => Extrapolate::Extend,
                ExtrapolateArg::Clamp => Extrapolate::Clamp,
                ExtrapolateArg::Nan => Extrapolate::Nan,
            };
            Sampling::at(hermite::io::read_parameters(params)?, extrapolate)
        }
    };
    sampling.validate()?;
    let derivatives = Derivatives::from_order(args.derivatives.unwrap_or(0))
        .expect("clap keeps the order to 1 or 2");
    if format == Format::Svg
        && (given.iter().any(|&g| g)
            || args.derivatives.is_some()
            || args.precision == Precision::F64)
    {
        return Err(Error::Invalid(
            "svg output writes the exact Bézier segments: --samples, --tolerance, --at, \
             --spacing, --derivatives and --precision do not apply"
                .into(),
        ));
    }
    if let Some(out) = &args.output {
        let mut read = hermite::io::files_read(Path::new(&args.input));
        read.extend(args.at.iter().flat_map(|p| hermite::io::files_read(p)));
        let written = hermite::io::files_written(out, format, &sampling, derivatives);
        hermite::io::refuse_overwriting_inputs(&read, &written)?;
    }
    let started = Instant::now();
    // Progress on standard error while the samples go to a file, not while they go to the
    // terminal or through a pipe to a reader that may share it.
    let watch = args.output.is_some() || progress::stdout_is_a_file();
    let step = progress::spinner(format!("reading {}", args.input), watch);
    let batch = hermite::io::read_input(&args.input, &defaults)?;
    step.set_message(format!("solving {} splines", batch.len()));
    let curves = hermite::solve(batch);
    if let Some(d) = args.spacing.filter(|_| format != Format::Svg) {
        step.set_message(format!(
            "placing samples {} apart",
            hermite::testing::shortest(d)
        ));
        sampling = Sampling::at(spacing::parameters(&curves, d)?, Extrapolate::Clamp);
    }
    drop(step);
    if format == Format::Svg {
        hermite::io::write_svg(args.output.as_deref(), &curves)?;
        if let Some(path) = args.output.as_ref().filter(|_| !progress::quiet()) {
            eprintln!(
                "hermite: {} splines ({} Bézier segments) in {:.3} s -> {}",
                curves.len(),
                curves.total_segments(),
                started.elapsed().as_secs_f64(),
                path.display()
            );
        }
        return Ok(ExitCode::SUCCESS);
    }
    let (backend, written) = if args.precision == Precision::F64 {
        if args.backend == BackendChoice::Gpu {
            return Err(Error::Invalid(
                "--precision f64: the GPU kernels compute in f32; use --backend cpu for the \
                 f64 reference"
                    .into(),
            ));
        }
        let written =
            hermite::io::write_samples(args.output.as_deref(), format, &curves, |sink| {
                let mut counted = progress::Counted::new(sink, watch);
                hermite::cpu::stream_reference(&curves, &sampling, derivatives, &mut counted)
            })?;
        ("cpu (f64 reference)".to_string(), written)
    } else {
        let backend = Backend::open(args.backend)?;
        let written =
            hermite::io::write_samples(args.output.as_deref(), format, &curves, |sink| {
                let mut counted = progress::Counted::new(sink, watch);
                backend.stream(&curves, &sampling, derivatives, &mut counted)
            })?;
        (backend.describe(), written)
    };
    if let Some(path) = args.output.as_ref().filter(|_| !progress::quiet()) {
        eprintln!(
            "hermite: {written} samples of {} splines on {} in {:.3} s -> {}",
            curves.len(),
            backend,
            started.elapsed().as_secs_f64(),
            path.display()
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// The five-point example (DESIGN.md §1): natural ends, uniform knots.
fn five_points() -> Result<hermite::Batch> {
    let mut batch = hermite::Batch::new(2)?;
    batch.push(
        &[0.0, 0.0, 1.0, 2.0, 3.0, 3.0, 6.0, 3.0, 8.0, 0.0],
        End::Natural,
        &Knots::Uniform,
    )?;
    Ok(batch)
}

fn demo() -> Result<ExitCode> {
    println!("1. The five-point example: natural end, uniform knots");
    let example = hermite::solve(five_points()?);
    for (i, m) in example.slopes(0).chunks(2).enumerate() {
        println!("   D_{i} = ({:.6}, {:.6})", m[0], m[1]);
    }
    for x in [0.5, 1.5, 2.5, 3.5] {
        let e = example.eval(0, x);
        println!("   p({x}) = ({:.6}, {:.6})", e.value[0], e.value[1]);
    }
    let backend = match open_gpu() {
        Ok(gpu) => Backend::Gpu(Box::new(gpu)),
        Err(e) => {
            eprintln!("hermite: no GPU ({e}); the demo runs on the CPU");
            Backend::Cpu
        }
    };
    let (splines, points, per) = (20_000, 16, 32);
    let sampling = Sampling::per_segment(per);
    println!(
        "2. A generated batch: {splines} natural splines x {points} points, {per} samples per segment, on {}",
        backend.describe()
    );
    let t = Instant::now();
    let batch = random::uniform(2, splines, points, 7);
    let generated = t.elapsed();
    let t = Instant::now();
    let curves = hermite::solve(batch);
    let solved = t.elapsed();
    let t = Instant::now();
    let samples = backend.evaluate(&curves, &sampling, Derivatives::First)?;
    let first = t.elapsed();
    let t = Instant::now();
    let samples_again = backend.evaluate(&curves, &sampling, Derivatives::First)?;
    let again = t.elapsed();
    if samples != samples_again {
        return Err(Error::gpu("two evaluations of the same batch differ"));
    }
    let t = Instant::now();
    let c = hermite::check::compare(&curves, &samples)?;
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
    let path = std::env::temp_dir().join("hermite-demo.png");
    let shown = 30;
    let t = Instant::now();
    let mut batch = five_points()?;
    let generated = random::uniform(2, shown, points, 7);
    for s in 0..shown {
        // The generated splines, in [-1, 1]², moved and scaled under the example.
        let p: Vec<f64> = generated.points(s).iter().map(|v| 4.0 + 3.0 * v).collect();
        batch.push(&p, End::Natural, &Knots::Uniform)?;
    }
    let curves = hermite::solve(batch);
    let picture = hermite::render::Picture::DEFAULT.with_size([1024, 768])?;
    let (image, on) = match &backend {
        Backend::Gpu(gpu) => (
            hermite::gpu::render::render(gpu, &curves, &picture)?,
            "on the GPU (samples within a quarter pixel, left on the device)",
        ),
        Backend::Cpu => (
            hermite::render::cpu::render(&curves, &picture)?,
            "on the CPU (samples within a quarter pixel, the GPU's tiles drawn by their CPU twin)",
        ),
    };
    hermite::io::png::write(&path, image.width, image.height, &image.rgba)?;
    println!(
        "3. The picture: the five-point example and {shown} generated splines drawn {on} in \
         {:.1} ms -> {}",
        t.elapsed().as_secs_f64() * 1e3,
        path.display()
    );
    Ok(if c.passed() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
