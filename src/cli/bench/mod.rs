//! `hermite bench`: every phase timed against ceilings measured in the same run — a plain
//! CPU store loop writing the same output (memory-write ceiling) and, for the GPU, the
//! `store_only` kernel writing the same output with the same dispatch shape.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

use rayon::prelude::*;

use hermite::gpu::{Gpu, Kernel, Shape, Transfer};
use hermite::{ChunkOut, Curves, Derivatives, Error, Layout, Result, Sampling};

use super::random;
use super::report::{Adapter, Host, VERSION};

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
    #[arg(long, value_enum, default_value_t = Which::Both)]
    pub backend: Which,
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
    /// Compare with BASELINE, the output of an earlier `hermite bench --json`: run its
    /// configuration, report each ratio to its ceiling against the baseline's, and exit 1
    /// when one falls by more than the margin.
    #[arg(long, value_name = "BASELINE", conflicts_with_all = [
        "splines", "points", "samples", "dim", "backend", "runs", "chunk_mib", "tolerance",
        "sweep", "render"])]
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
          value_parser = super::render::parse_size, requires = "render")]
    pub size: [u32; 2],
    /// The kernel shape and memory path (from a baseline; else the environment's).
    #[arg(skip)]
    pub shape: Option<Shape>,
    #[arg(skip)]
    pub transfer: Option<Transfer>,
}

/// `--backend` of `hermite bench`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Which {
    /// The GPU only.
    Gpu,
    /// The CPU only.
    Cpu,
    /// Both, side by side.
    Both,
}

/// The GPU, with the chunk size asked for.
fn gpu(o: &Options) -> Result<Gpu> {
    let mut gpu = super::open_gpu()?;
    if let Some(mib) = o.chunk_mib {
        gpu.set_max_chunk_bytes(Some(mib.max(1).saturating_mul(1 << 20)));
    }
    if let Some(shape) = o.shape {
        gpu.set_shape(shape);
    }
    if let Some(transfer) = o.transfer {
        gpu.set_transfer(transfer)?;
    }
    Ok(gpu)
}

/// The median of `runs` timings of `f`.
fn median(runs: usize, mut f: impl FnMut() -> Result<Duration>) -> Result<Duration> {
    medians(runs, |_| f()).map(|[d]| d)
}

/// Medians of N measurements taken in turn, run after run ([`interleaved`]).
fn medians<const N: usize>(
    runs: usize,
    f: impl FnMut(usize) -> Result<Duration>,
) -> Result<[Duration; N]> {
    Ok(interleaved(runs, f)?.map(|t| middle(&t)))
}

/// N measurements taken in turn, run after run (`f(i)` takes measurement `i`), so that the
/// shared machine's drift hits each alike and their ratios stay fair: every run's times.
fn interleaved<const N: usize>(
    runs: usize,
    mut f: impl FnMut(usize) -> Result<Duration>,
) -> Result<[Vec<Duration>; N]> {
    let mut times: [Vec<Duration>; N] = std::array::from_fn(|_| Vec::new());
    let runs = runs.max(1);
    let progress = super::progress::bar((runs * N) as u64, "measurements", true);
    for run in 0..runs {
        progress.set_message(format!("bench run {} of {runs}", run + 1));
        for (i, t) in times.iter_mut().enumerate() {
            t.push(f(i)?);
            progress.inc(1);
        }
    }
    Ok(times)
}

/// The median of some times.
fn middle(times: &[Duration]) -> Duration {
    let mut t = times.to_vec();
    t.sort();
    t[t.len() / 2]
}

/// A ratio of two measurements taken in the same runs (a ceiling's time over a kernel's):
/// the median of the runs' ratios, and their spread (half the interquartile range over
/// the median; 0 for a single run), which `--compare` reads as the noise.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Ratio {
    median: f64,
    spread: f64,
}

impl Ratio {
    fn of(numerator: &[Duration], denominator: &[Duration]) -> Self {
        let mut r: Vec<f64> = numerator
            .iter()
            .zip(denominator)
            .map(|(n, d)| n.as_secs_f64() / d.as_secs_f64())
            .collect();
        r.sort_by(f64::total_cmp);
        let n = r.len();
        let median = r[n / 2];
        Ratio {
            median,
            spread: (r[(3 * n) / 4] - r[n / 4]) / 2.0 / median,
        }
    }
}

fn time(f: impl FnOnce()) -> Duration {
    let t = Instant::now();
    f();
    t.elapsed()
}

/// A plain parallel store loop over `out` (the memory-write ceiling).
fn store_loop(out: &mut [f32]) {
    out.par_chunks_mut(1 << 16)
        .enumerate()
        .for_each(|(i, c)| c.fill(i as f32));
}

/// The batch measured, common to both backends.
#[derive(Debug, Clone, serde::Serialize)]
struct BatchFigures {
    splines: usize,
    points: usize,
    samples_per_segment: u32,
    dim: usize,
    samples: usize,
    output_bytes: usize,
    /// Runs per figure (the medians of as many interleaved runs).
    runs: usize,
    /// `--chunk-mib`, if given.
    chunk_mib: Option<u64>,
}

/// The slope solve, common to both backends.
#[derive(Debug, Clone, Copy, serde::Serialize)]
struct SolveFigures {
    /// The solve reusing the memory of the previous result (steady state).
    solve_s: f64,
    solve_knots_per_s: f64,
    /// The solve into freshly allocated memory (page faults included).
    solve_fresh_memory_s: f64,
    solve_fresh_memory_knots_per_s: f64,
}

/// What only the CPU backend has.
#[derive(Debug, Clone, serde::Serialize)]
struct CpuOnly {
    /// The same evaluation into freshly allocated memory (page faults included).
    fresh_memory_samples_per_s: f64,
}

/// What only the GPU backend has.
#[derive(Debug, Clone, serde::Serialize)]
struct GpuOnly {
    adapter: Adapter,
    /// `tiles` or `lanes`.
    kernel_shape: String,
    /// `mapped` or `staging`.
    transfer: String,
    /// The store-only kernel: same output, same dispatch shape, same chunks.
    gpu_store_ceiling_samples_per_s: f64,
    /// Whether the device timed the kernels too (`TIMESTAMP_QUERY`); when it did not, the
    /// `device_` figures are null.
    timestamps: bool,
    /// The kernel and the store-only kernel on the device's clock (pass start to end).
    device_kernel_s: Option<f64>,
    device_kernel_samples_per_s: Option<f64>,
    device_store_ceiling_s: Option<f64>,
    device_kernel_fraction_of_ceiling: Option<f64>,
    device_kernel_fraction_of_ceiling_spread: Option<f64>,
    /// Packing control data into f32 tables and handing them to the device.
    upload_s: f64,
    /// Of which packing.
    pack_s: f64,
    /// Time the CPU spent waiting for the device (the rest overlaps).
    wait_s: f64,
    readback_s: f64,
    /// The output bytes of the largest chunk.
    chunk_bytes: u64,
}

#[derive(Debug, Clone, serde::Serialize)]
#[serde(untagged)]
enum Only {
    Cpu(CpuOnly),
    Gpu(Box<GpuOnly>),
}

/// The figures of one backend: the kernel (the GPU kernel alone, or the CPU evaluation into
/// touched memory) and end to end (solve + evaluate into the caller's memory) against the
/// backend's ceiling (the store-only kernel, or the CPU store loop).
#[derive(Debug, Clone, serde::Serialize)]
pub(super) struct Figures {
    /// "cpu" or "gpu".
    backend: &'static str,
    hermite_version: &'static str,
    /// The machine (lavapipe's speed is its CPU's).
    host: Host,
    /// What ran it: the adapter, or the CPU's thread count.
    device: String,
    #[serde(flatten)]
    batch: BatchFigures,
    #[serde(flatten)]
    solve: SolveFigures,
    /// The plain CPU store loop into touched memory (measured once per run of bench).
    cpu_store_ceiling_samples_per_s: f64,
    kernel_s: f64,
    kernel_samples_per_s: f64,
    end_to_end_s: f64,
    end_to_end_samples_per_s: f64,
    end_to_end_gb_per_s: f64,
    /// Medians of the runs' ratios of the ceiling's time to the kernel's (and to end to
    /// end), with their spreads: half the interquartile range over the median.
    kernel_fraction_of_ceiling: f64,
    kernel_fraction_of_ceiling_spread: f64,
    end_to_end_fraction_of_ceiling: f64,
    end_to_end_fraction_of_ceiling_spread: f64,
    chunks: usize,
    #[serde(flatten)]
    only: Only,
}

/// The batch, its solve timings and a touched output buffer, shared by both backends.
struct Setup {
    batch: hermite::Batch,
    curves: Curves,
    layout: Layout,
    out: Vec<f32>,
    spare: Vec<f64>,
    figures: BatchFigures,
    solve: SolveFigures,
}

impl Setup {
    fn new(o: &Options) -> Result<Self> {
        let batch = random::uniform(o.dim, o.splines, o.points, 1);
        let knots = batch.total_points() as f64;
        let fresh = median(o.runs, || {
            let b = batch.clone();
            let t = Instant::now();
            let c = hermite::solve(b);
            let d = t.elapsed();
            drop(c);
            Ok(d)
        })?;
        let mut setup = {
            let curves = hermite::solve(batch.clone());
            let layout = Layout::new(
                &curves,
                &Sampling::per_segment(o.samples),
                Derivatives::None,
            )?;
            let floats = layout.floats();
            hermite::testing::ensure_fits("the benchmark's output", floats as u128 * 4)?;
            let mut out = vec![0f32; floats];
            store_loop(&mut out); // touch every page once, outside the timings
            Setup {
                spare: hermite::solve(batch.clone()).into_spare(),
                figures: BatchFigures {
                    splines: o.splines,
                    points: o.points,
                    samples_per_segment: o.samples,
                    dim: o.dim,
                    samples: layout.len(),
                    output_bytes: floats * 4,
                    runs: o.runs.max(1),
                    chunk_mib: o.chunk_mib,
                },
                solve: SolveFigures {
                    solve_s: 0.0,
                    solve_knots_per_s: 0.0,
                    solve_fresh_memory_s: fresh.as_secs_f64(),
                    solve_fresh_memory_knots_per_s: knots / fresh.as_secs_f64(),
                },
                batch,
                curves,
                layout,
                out,
            }
        };
        // Steady state: a caller solving batch after batch hands the slopes' memory back.
        let solve = median(o.runs, || {
            let (c, d) = setup.solve_again();
            setup.give_back(c);
            Ok(d)
        })?;
        setup.solve.solve_s = solve.as_secs_f64();
        setup.solve.solve_knots_per_s = knots / solve.as_secs_f64();
        Ok(setup)
    }

    /// Solves the batch again into the spare memory of the last solve; the caller hands the
    /// result's memory back with [`Setup::give_back`].
    fn solve_again(&mut self) -> (Curves, Duration) {
        let b = self.batch.clone();
        let t = Instant::now();
        let c = hermite::solve_reusing(b, std::mem::take(&mut self.spare));
        let d = t.elapsed();
        (c, d)
    }

    fn give_back(&mut self, c: Curves) {
        self.spare = c.into_spare();
    }

    fn rate(&self, d: Duration) -> f64 {
        self.layout.len() as f64 / d.as_secs_f64()
    }

    /// The figures every backend has, from the runs' times: the CPU store loop, the
    /// backend's ceiling, its kernel and end to end.
    fn figures(
        &self,
        backend: &'static str,
        device: String,
        cpu_ceiling: Duration,
        [ceiling, kernel, e2e]: &[Vec<Duration>; 3],
        chunks: usize,
        only: Only,
    ) -> Figures {
        let (k, e) = (Ratio::of(ceiling, kernel), Ratio::of(ceiling, e2e));
        let (kernel, e2e) = (middle(kernel), middle(e2e));
        Figures {
            backend,
            hermite_version: VERSION,
            host: Host::here(),
            device,
            batch: self.figures.clone(),
            solve: self.solve,
            cpu_store_ceiling_samples_per_s: self.rate(cpu_ceiling),
            kernel_s: kernel.as_secs_f64(),
            kernel_samples_per_s: self.rate(kernel),
            end_to_end_s: e2e.as_secs_f64(),
            end_to_end_samples_per_s: self.rate(e2e),
            end_to_end_gb_per_s: self.figures.output_bytes as f64 / e2e.as_secs_f64() / 1e9,
            kernel_fraction_of_ceiling: k.median,
            kernel_fraction_of_ceiling_spread: k.spread,
            end_to_end_fraction_of_ceiling: e.median,
            end_to_end_fraction_of_ceiling_spread: e.spread,
            chunks,
            only,
        }
    }
}

/// The CPU store ceiling, interleaved with the CPU evaluation when that is measured too.
fn cpu_figures(o: &Options, setup: &mut Setup) -> Result<(Duration, Option<Figures>)> {
    if o.backend == Which::Gpu {
        let ceiling = median(o.runs, || Ok(time(|| store_loop(&mut setup.out))))?;
        return Ok((ceiling, None));
    }
    let sampling = Sampling::per_segment(o.samples);
    let times = interleaved(o.runs, |i| {
        Ok(match i {
            0 => time(|| store_loop(&mut setup.out)),
            1 => {
                let t = Instant::now();
                hermite::cpu::evaluate_into(
                    &setup.curves,
                    &setup.layout,
                    &mut setup.out,
                    None,
                    None,
                )?;
                t.elapsed()
            }
            _ => {
                let (c, solved) = setup.solve_again();
                let t = Instant::now();
                hermite::cpu::evaluate_into(&c, &setup.layout, &mut setup.out, None, None)?;
                let d = solved + t.elapsed();
                setup.give_back(c);
                d
            }
        })
    })?;
    let fresh = median(o.runs, || {
        let t = Instant::now();
        let s = hermite::cpu::evaluate(&setup.curves, &sampling, Derivatives::None)?;
        let d = t.elapsed();
        drop(s);
        Ok(d)
    })?;
    let only = Only::Cpu(CpuOnly {
        fresh_memory_samples_per_s: setup.rate(fresh),
    });
    let device = format!("{} threads", rayon::current_num_threads());
    let ceiling = middle(&times[0]);
    let f = setup.figures("cpu", device, ceiling, &times, 1, only);
    Ok((ceiling, Some(f)))
}

/// The store-only kernel, the kernel and the GPU end to end, interleaved.
fn gpu_figures(o: &Options, setup: &mut Setup, cpu_ceiling: Duration) -> Result<Figures> {
    let gpu = gpu(o)?;
    let sampling = Sampling::per_segment(o.samples);
    // Warm up: pipelines and buffers are made on first use.
    gpu.time_kernel(&setup.curves, &sampling, Kernel::StoreOnly)?;
    gpu.time_kernel(&setup.curves, &sampling, Kernel::Eval)?;
    let mut phases = Vec::new();
    let mut on_device: [Vec<Duration>; 2] = Default::default();
    let dim = o.dim;
    let times = interleaved(o.runs, |i| {
        if i < 2 {
            let kernel = [Kernel::StoreOnly, Kernel::Eval][i];
            let t = gpu.time_kernel(&setup.curves, &sampling, kernel)?;
            on_device[i].extend(t.device);
            return Ok(t.wall);
        }
        let (c, solved) = setup.solve_again();
        let t = Instant::now();
        let out = &mut setup.out;
        let mut copy = |chunk: &ChunkOut<'_>| {
            let range = chunk.samples.start * dim..chunk.samples.end * dim;
            hermite::testing::parallel_copy(&mut out[range], chunk.points);
            Ok(())
        };
        let timings = gpu.stream(&c, &sampling, Derivatives::None, &mut copy)?;
        let d = solved + t.elapsed();
        setup.give_back(c);
        phases.push((d, timings));
        Ok(d)
    })?;
    phases.sort_by_key(|p| p.0);
    let t = phases[phases.len() / 2].1;
    let [store, kernel] = &on_device;
    let timed = !kernel.is_empty();
    let device_ratio = timed.then(|| Ratio::of(store, kernel));
    let only = Only::Gpu(Box::new(GpuOnly {
        adapter: Adapter::of(gpu.info()),
        kernel_shape: format!("{:?}", gpu.shape()).to_lowercase(),
        transfer: format!("{:?}", gpu.transfer()).to_lowercase(),
        gpu_store_ceiling_samples_per_s: setup.rate(middle(&times[0])),
        timestamps: timed,
        device_kernel_s: timed.then(|| middle(kernel).as_secs_f64()),
        device_kernel_samples_per_s: timed.then(|| setup.rate(middle(kernel))),
        device_store_ceiling_s: timed.then(|| middle(store).as_secs_f64()),
        device_kernel_fraction_of_ceiling: device_ratio.map(|r| r.median),
        device_kernel_fraction_of_ceiling_spread: device_ratio.map(|r| r.spread),
        upload_s: (t.pack + t.upload).as_secs_f64(),
        pack_s: t.pack.as_secs_f64(),
        wait_s: t.wait.as_secs_f64(),
        readback_s: t.readback.as_secs_f64(),
        chunk_bytes: t.chunk_bytes,
    }));
    Ok(setup.figures("gpu", gpu.describe(), cpu_ceiling, &times, t.chunks, only))
}

/// Runs the benchmark.
pub fn run(o: &Options) -> Result<ExitCode> {
    validate(o)?;
    if o.sweep {
        return sweep(o);
    }
    if o.render {
        return render(o);
    }
    if let Some(t) = o.tolerance {
        return tolerance(o, t);
    }
    print(o.json, &measure(o)?);
    Ok(ExitCode::SUCCESS)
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

/// The figures of each backend `o` asks for.
pub(super) fn measure(o: &Options) -> Result<Vec<Figures>> {
    let mut setup = Setup::new(o)?;
    let (cpu_ceiling, cpu) = cpu_figures(o, &mut setup)?;
    let mut results: Vec<Figures> = cpu.into_iter().collect();
    if o.backend != Which::Cpu {
        results.push(gpu_figures(o, &mut setup, cpu_ceiling)?);
    }
    Ok(results)
}

/// Prints figures as JSON lines or as tables.
pub(super) fn print(json: bool, figures: &[Figures]) {
    for f in figures {
        if json {
            println!("{}", serde_json::to_string(f).expect("figures serialise"));
        } else {
            print_table(f);
        }
    }
}

fn print_table(f: &Figures) {
    let ms = |s: f64| format!("{:9.2} ms", s * 1e3);
    let m = |r: f64| format!("{:8.0} M samples/s", r / 1e6);
    let (b, v) = (&f.batch, &f.solve);
    println!("== {} on {} ==", f.backend, f.device);
    println!("host: {}; hermite {}", f.host.describe(), f.hermite_version);
    println!(
        "batch: {} splines x {} points, {} samples per segment, dim {}: {} samples, {:.1} MB out, {} chunk(s)",
        b.splines,
        b.points,
        b.samples_per_segment,
        b.dim,
        b.samples,
        b.output_bytes as f64 / 1e6,
        f.chunks
    );
    let gpu = match &f.only {
        Only::Gpu(g) => Some(g),
        Only::Cpu(_) => None,
    };
    if let Some(g) = gpu {
        println!(
            "chunks of up to {:.1} MB (--chunk-mib to change)",
            g.chunk_bytes as f64 / 1e6
        );
    }
    println!(
        "solve            {}  {:8.0} M knots/s  (reusing memory; into fresh memory {:.2} ms, {:.0} M knots/s)",
        ms(v.solve_s),
        v.solve_knots_per_s / 1e6,
        v.solve_fresh_memory_s * 1e3,
        v.solve_fresh_memory_knots_per_s / 1e6
    );
    println!(
        "cpu store loop   {}  (memory-write ceiling, touched memory)",
        m(f.cpu_store_ceiling_samples_per_s)
    );
    if let Some(g) = gpu {
        println!(
            "store-only kernel{}  (GPU ceiling, same output and dispatch)",
            m(g.gpu_store_ceiling_samples_per_s)
        );
        println!(
            "pack + upload    {}  (packing {:.2} ms)",
            ms(g.upload_s),
            g.pack_s * 1e3
        );
    }
    println!(
        "{}       {}  {}  {:5.1}% of ceiling (±{:.1}%)",
        if gpu.is_some() {
            "kernel    "
        } else {
            "evaluate  "
        },
        ms(f.kernel_s),
        m(f.kernel_samples_per_s),
        100.0 * f.kernel_fraction_of_ceiling,
        100.0 * f.kernel_fraction_of_ceiling_spread
    );
    if let Some(g) = gpu {
        match (g.device_kernel_s, g.device_kernel_fraction_of_ceiling) {
            (Some(k), Some(r)) => println!(
                "kernel, device clock {}  {}  {:5.1}% of the store-only kernel on the device's clock (wall times above: submit to done)",
                ms(k),
                m(f.batch.samples as f64 / k),
                100.0 * r
            ),
            _ => println!(
                "device timestamps: not offered by {} (kernel times are wall times, submit to done)",
                g.adapter.name
            ),
        }
    }
    match &f.only {
        Only::Cpu(c) => println!(
            "evaluate (fresh memory, page faults included)    {}",
            m(c.fresh_memory_samples_per_s)
        ),
        Only::Gpu(g) => println!(
            "readback         {}  (and {:.2} ms waiting for the device)",
            ms(g.readback_s),
            g.wait_s * 1e3
        ),
    }
    println!(
        "end to end       {}  {}  {:5.2} GB/s  {:5.1}% of ceiling  (solve + evaluate into the caller's memory)",
        ms(f.end_to_end_s),
        m(f.end_to_end_samples_per_s),
        f.end_to_end_gb_per_s,
        100.0 * f.end_to_end_fraction_of_ceiling
    );
}

/// `hermite bench --tolerance T`: per backend, the placement, the evaluation of the placed
/// samples and the whole (solve + place + evaluate into touched memory), interleaved with
/// the store ceiling of the same output and with the same backend's whole at `--samples`
/// per segment (the rate a tolerance's is held to), and the points per segment against
/// the uniform bound `ceil(sqrt(max |c''| / 8T))`.
fn tolerance(o: &Options, t: f64) -> Result<ExitCode> {
    hermite::tolerance::validate(t)?;
    let batch = random::uniform(o.dim, o.splines, o.points, 1);
    let curves = hermite::solve(batch.clone());
    let sampling = Sampling::Tolerance(t);
    let layout = Layout::new(&curves, &sampling, Derivatives::None)?;
    let segments = curves.total_segments();
    let uniform: usize = hermite::with_dim!(o.dim, D => (0..curves.len())
        .map(|s| (0..curves.segments(s)).map(|k| {
            let l = hermite::tolerance::Local::<D>::of(&curves, s, k);
            let norm = |v: [f64; D]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
            let most = norm(l.d2(0.0)).max(norm(l.d2(1.0)));
            ((most / (8.0 * t)).sqrt().ceil() as usize).max(1)
        }).sum::<usize>())
        .sum());
    let mut out = vec![0f32; layout.floats()];
    store_loop(&mut out);
    let gpu = if o.backend == Which::Cpu {
        None
    } else {
        Some(gpu(o)?)
    };
    let dim = o.dim;
    let uniform_sampling = Sampling::per_segment(o.samples);
    let uniform_layout = Layout::new(&curves, &uniform_sampling, Derivatives::None)?;
    let mut uniform_out = vec![0f32; uniform_layout.floats()];
    // The GPU places its own samples (in f32: a few more or fewer than the CPU's).
    let copy_into = |out: &mut Vec<f32>,
                     gpu: &hermite::gpu::Gpu,
                     c: &Curves,
                     sampling: &Sampling|
     -> Result<()> {
        let mut copy = |chunk: &ChunkOut<'_>| {
            let range = chunk.samples.start * dim..chunk.samples.end * dim;
            if out.len() < range.end {
                out.resize(range.end, 0.0);
            }
            hermite::testing::parallel_copy(&mut out[range], chunk.points);
            Ok(())
        };
        gpu.stream(c, sampling, Derivatives::None, &mut copy)
            .map(|_| ())
    };
    // One untimed GPU run of each, as the CPU's layout and touched output above: its sample
    // count, and its output memory allocated before the timed runs write into it.
    let (mut gpu_out, mut gpu_uniform_out) = (Vec::new(), Vec::new());
    let gpu_samples = match &gpu {
        Some(g) => {
            copy_into(&mut gpu_out, g, &curves, &sampling)?;
            copy_into(&mut gpu_uniform_out, g, &curves, &uniform_sampling)?;
            gpu_out.len() / dim
        }
        None => 0,
    };
    // Each backend's whole: solve, sample, evaluate into touched memory.
    let cpu_whole = |sampling: &Sampling, out: &mut Vec<f32>| -> Result<()> {
        let c = hermite::solve(batch.clone());
        let l = Layout::new(&c, sampling, Derivatives::None)?;
        hermite::cpu::evaluate_into(&c, &l, out, None, None)
    };
    let gpu_whole = |sampling: &Sampling, out: &mut Vec<f32>| -> Result<()> {
        match &gpu {
            Some(g) => copy_into(out, g, &hermite::solve(batch.clone()), sampling),
            None => Ok(()),
        }
    };
    // 0: store ceiling, 1: placement, 2: CPU whole, 3: GPU whole, 4 and 5: the same at
    // --samples.
    let [ceiling, place, cpu, gpu_whole, cpu_uniform, gpu_uniform] = medians(o.runs, |i| {
        let t0 = Instant::now();
        match i {
            0 => store_loop(&mut out),
            1 => drop(Layout::new(&curves, &sampling, Derivatives::None)?),
            2 => cpu_whole(&sampling, &mut out)?,
            3 => gpu_whole(&sampling, &mut gpu_out)?,
            4 => cpu_whole(&uniform_sampling, &mut uniform_out)?,
            _ => gpu_whole(&uniform_sampling, &mut gpu_uniform_out)?,
        }
        Ok(t0.elapsed())
    })?;
    let mut rows = vec![("cpu", cpu, layout.len(), cpu_uniform)];
    if gpu.is_some() {
        rows.push(("gpu", gpu_whole, gpu_samples, gpu_uniform));
    }
    // The store ceiling is per CPU sample; the rates are per backend's own.
    let ceiling_rate = layout.len() as f64 / ceiling.as_secs_f64();
    let uniform_samples = uniform_layout.len() as f64;
    for (backend, d, samples, uniform_d) in rows {
        let rate = |d: Duration| samples as f64 / d.as_secs_f64();
        let uniform_rate = uniform_samples / uniform_d.as_secs_f64();
        let per_segment = (samples - curves.len()) as f64 / segments as f64;
        let fraction = rate(d) / ceiling_rate;
        let device = match (backend, &gpu) {
            ("gpu", Some(g)) => g.describe(),
            _ => format!("{} threads", rayon::current_num_threads()),
        };
        let adapter = match (backend, &gpu) {
            ("gpu", Some(g)) => Some(Adapter::of(g.info())),
            _ => None,
        };
        let f = serde_json::json!({
            "backend": backend, "device": device, "tolerance": t,
            "hermite_version": VERSION, "host": Host::here(), "adapter": adapter,
            "splines": o.splines, "points": o.points, "dim": o.dim,
            "samples": samples, "points_per_segment": per_segment,
            "uniform_bound_points_per_segment": uniform as f64 / segments as f64,
            // The CPU's placement alone; the GPU places on the device, inside its whole.
            "place_s": (backend == "cpu").then_some(place.as_secs_f64()),
            "end_to_end_s": d.as_secs_f64(), "end_to_end_points_per_s": rate(d),
            "cpu_store_ceiling_samples_per_s": ceiling_rate,
            "end_to_end_fraction_of_ceiling": fraction,
            "uniform_samples_per_segment": o.samples,
            "uniform_end_to_end_samples_per_s": uniform_rate,
            "fraction_of_uniform": rate(d) / uniform_rate,
        });
        if o.json {
            println!("{f}");
        } else {
            let placement = if backend == "cpu" {
                format!("placement {:.1} ms, ", place.as_secs_f64() * 1e3)
            } else {
                "placed on the device, ".to_string()
            };
            println!(
                "{backend:>4} on {device}: T = {t:e}, {per_segment:.2} points per segment (uniform bound {:.2}), {placement}\
                 end to end (solve + place + evaluate) {:.1} ms, {:.0} M points/s, {:.1} % of the store ceiling, \
                 {:.1} % of --samples {} on the same backend ({:.0} M samples/s)",
                uniform as f64 / segments as f64,
                d.as_secs_f64() * 1e3,
                rate(d) / 1e6,
                100.0 * fraction,
                100.0 * rate(d) / uniform_rate,
                o.samples,
                uniform_rate / 1e6,
            );
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// Peak resident memory of this process so far (`VmHWM`), in bytes, where Linux reports it.
fn peak_memory() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    Some(line.split_whitespace().nth(1)?.parse::<u64>().ok()? * 1024)
}

fn sweep(o: &Options) -> Result<ExitCode> {
    let per_spline = (o.points - 1) * o.samples as usize + 1;
    let gpu = if o.backend == Which::Cpu {
        None
    } else {
        Some(gpu(o)?)
    };
    let sampling = Sampling::per_segment(o.samples);
    let mut buffer = Vec::new();
    if !o.json {
        println!("total samples  backend  seconds  M samples/s  ns/sample  peak memory MB");
    }
    for exp in 5..=9 {
        let splines = (10usize.pow(exp) / per_spline).max(1);
        let curves = hermite::solve(random::uniform(o.dim, splines, o.points, exp.into()));
        let total = Layout::new(&curves, &sampling, Derivatives::None)?.len();
        let mut rows = Vec::new();
        if o.backend != Which::Gpu {
            let mut consume = |c: &ChunkOut<'_>| {
                std::hint::black_box(c.points);
                Ok(())
            };
            hermite::cpu::stream(&curves, &sampling, Derivatives::None, &mut consume)?;
            let d = median(o.runs, || {
                let t = Instant::now();
                hermite::cpu::stream(&curves, &sampling, Derivatives::None, &mut consume)?;
                Ok(t.elapsed())
            })?;
            rows.push(("cpu", d));
        }
        if let Some(gpu) = &gpu {
            let mut copy = |c: &ChunkOut<'_>| {
                let n = c.points.len();
                buffer.resize(buffer.len().max(n), 0.0);
                buffer[..n].copy_from_slice(c.points);
                Ok(())
            };
            gpu.stream(&curves, &sampling, Derivatives::None, &mut copy)?;
            let d = median(o.runs, || {
                let t = Instant::now();
                gpu.stream(&curves, &sampling, Derivatives::None, &mut copy)?;
                Ok(t.elapsed())
            })?;
            rows.push(("gpu", d));
        }
        let peak = peak_memory().map_or(f64::NAN, |b| b as f64 / 1e6);
        for (backend, d) in rows {
            let s = d.as_secs_f64();
            if o.json {
                println!(
                    "{}",
                    serde_json::json!({"sweep": true, "backend": backend, "samples": total, "seconds": s,
                        "hermite_version": VERSION, "host": Host::here(),
                        "adapter": (backend == "gpu").then(|| gpu.as_ref().map(|g| Adapter::of(g.info()))).flatten(),
                        "samples_per_s": total as f64 / s, "peak_memory_bytes": peak * 1e6})
                );
            } else {
                println!(
                    "{total:>13}  {backend:>7}  {s:7.3}  {:11.0}  {:9.2}  {peak:14.0}",
                    total as f64 / s / 1e6,
                    s * 1e9 / total as f64
                );
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// `hermite bench --render`: per frame, interleaved run by run, (0) `hermite render`'s
/// path end to end (solve, samples within a quarter pixel, evaluated on the device, drawn,
/// read back), (1) a frame from device-resident samples (evaluate per segment into a
/// [`hermite::gpu::Resident`], draw, read back), (2) the path a renderer takes without this
/// crate (evaluate on the CPU, upload a vertex buffer, draw, read back), (3) tiny-skia
/// stroking the exact Béziers on the CPU with rayon (one pixmap per thread, composited).
fn render(o: &Options) -> Result<ExitCode> {
    use hermite::gpu::render::{self as draw, Canvas, FORMAT, Method, Picture, Renderer, Style};
    if o.dim < 2 {
        return Err(Error::Invalid(
            "bench --render draws x and y: --dim 2 to 4".into(),
        ));
    }
    let gpu = gpu(o)?;
    draw::check_size(o.size, gpu.limits())?;
    let batch = random::uniform(o.dim, o.splines, o.points, 1);
    let curves = hermite::solve(batch.clone());
    let sampling = Sampling::per_segment(o.samples);
    let layout = Layout::new(&curves, &sampling, Derivatives::None)?;
    let view = draw::view_of(&curves, o.size);
    let placed = Layout::new(&curves, &draw::sampling_for(&view), Derivatives::None)?;
    let style = Style::default();
    let renderer = Renderer::new(gpu.device(), FORMAT)?;
    let canvas = Canvas::new(&gpu, &curves, &layout, o.size)?;
    // The rasteriser `Method::Auto` picks for the frames, and the other one, timed on the
    // resident frame as well.
    let cover = canvas.spans.cover(&view, &style);
    let (chosen, other) = if cover >= draw::DENSE {
        (Method::Tiles, Method::Triangles)
    } else {
        (Method::Triangles, Method::Tiles)
    };
    let mut other_renderer = Renderer::new(gpu.device(), FORMAT)?;
    other_renderer.set_method(other);
    let threads = rayon::current_num_threads();
    let picture = Picture::DEFAULT.with_size(o.size)?;
    // The upload path's vertex buffer, made once as a renderer would.
    let upload = gpu.device().create_buffer(&wgpu::BufferDescriptor {
        label: Some("uploaded samples"),
        size: (layout.floats() * 4).max(16) as u64,
        usage: wgpu::BufferUsages::VERTEX
            | wgpu::BufferUsages::STORAGE
            | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut host = vec![0f32; layout.floats()];
    store_loop(&mut host);
    let mut ink = [0u64; 5];
    let mut count = |i: usize, rgba: &[u8]| {
        ink[i] = rgba.iter().map(|&v| u64::from(255 - v)).sum();
    };
    // The upload path's samples: evaluated on the CPU, written to the vertex buffer.
    let upload_samples = |host: &mut Vec<f32>| -> Result<()> {
        hermite::cpu::evaluate_into(&curves, &layout, host, None, None)?;
        gpu.queue()
            .write_buffer(&upload, 0, bytemuck::cast_slice(host));
        Ok(())
    };
    // The resident frames' buffers, made once as the upload's are (and as a renderer
    // would, re-evaluating into them frame after frame).
    let held = gpu.evaluate_resident(&curves, &sampling, Derivatives::None)?;
    // Warm up: pipelines, the spans, the first touch of every buffer.
    draw::render(&gpu, &curves, &picture)?;
    let times = interleaved(o.runs, |i| {
        let t = Instant::now();
        match i {
            0 => {
                let c = hermite::solve(batch.clone());
                let image = draw::render(&gpu, &c, &picture)?;
                count(0, &image.rgba);
            }
            1 => {
                gpu.evaluate_resident_into(&curves, &held)?;
                let image = canvas.draw(&gpu, &renderer, &held.points, &view, &style)?;
                count(1, &image.rgba);
            }
            2 => {
                upload_samples(&mut host)?;
                let image = canvas.draw(&gpu, &renderer, &upload, &view, &style)?;
                count(2, &image.rgba);
            }
            3 => {
                let pixmap = super::skia::draw(&curves, &view, &style, threads);
                count(3, pixmap.data());
            }
            // The two frames' samples alone, without the draw they share: evaluated into
            // device buffers, against evaluated on the CPU and uploaded (waited for).
            4 => gpu.evaluate_resident_into(&curves, &held)?,
            5 => {
                upload_samples(&mut host)?;
                gpu.queue().submit([]);
                gpu.device()
                    .poll(wgpu::PollType::wait_indefinitely())
                    .map_err(|e| Error::gpu_from("waiting for the upload", e))?;
            }
            _ => {
                gpu.evaluate_resident_into(&curves, &held)?;
                let image = canvas.draw(&gpu, &other_renderer, &held.points, &view, &style)?;
                count(4, &image.rgba);
            }
        }
        Ok(t.elapsed())
    })?;
    let [
        command,
        resident,
        uploaded,
        skia,
        resident_samples,
        uploaded_samples,
        resident_other,
    ] = &times;
    let ratio = |a: &[Duration], b: &[Duration]| Ratio::of(a, b);
    let (vs_upload, vs_skia, command_vs_skia, samples_vs_upload) = (
        ratio(uploaded, resident),
        ratio(skia, resident),
        ratio(skia, command),
        ratio(uploaded_samples, resident_samples),
    );
    let ms = |t: &[Duration]| middle(t).as_secs_f64();
    let f = serde_json::json!({
        "render": true, "hermite_version": VERSION, "host": Host::here(),
        "device": gpu.describe(), "adapter": Adapter::of(gpu.info()),
        "splines": o.splines, "points": o.points, "dim": o.dim,
        "samples_per_segment": o.samples, "samples": layout.len(),
        "render_samples": placed.len(),
        "width": o.size[0], "height": o.size[1], "line_width": style.line_width,
        "runs": o.runs.max(1), "tiny_skia_threads": threads,
        "render_end_to_end_s": ms(command),
        "resident_frame_s": ms(resident),
        "upload_frame_s": ms(uploaded),
        "tiny_skia_s": ms(skia),
        "upload_over_resident": vs_upload.median,
        "upload_over_resident_spread": vs_upload.spread,
        "resident_samples_s": ms(resident_samples),
        "upload_samples_s": ms(uploaded_samples),
        "upload_samples_over_resident_samples": samples_vs_upload.median,
        "upload_samples_over_resident_samples_spread": samples_vs_upload.spread,
        "tiny_skia_over_resident": vs_skia.median,
        "tiny_skia_over_resident_spread": vs_skia.spread,
        "tiny_skia_over_render_end_to_end": command_vs_skia.median,
        "tiny_skia_over_render_end_to_end_spread": command_vs_skia.spread,
        "ink_relative_to_tiny_skia": ink.map(|v| v as f64 / ink[3].max(1) as f64),
        "cover": cover, "raster": format!("{chosen:?}").to_lowercase(),
        "resident_frame_other_raster_s": ms(resident_other),
        "other_raster_over_resident": ratio(resident_other, resident).median,
        "other_raster_over_resident_spread": ratio(resident_other, resident).spread,
    });
    if o.json {
        println!("{f}");
        return Ok(ExitCode::SUCCESS);
    }
    println!("== render on {} ==", gpu.describe());
    println!("host: {}; hermite {VERSION}", Host::here().describe());
    println!(
        "batch: {} splines x {} points, dim {}, {}x{} px, {} px strokes; medians of {} interleaved runs",
        o.splines,
        o.points,
        o.dim,
        o.size[0],
        o.size[1],
        style.line_width,
        o.runs.max(1)
    );
    println!(
        "hermite render, end to end  {:9.1} ms  (solve, {} samples within 1/4 px, evaluate on the device, draw, read back)",
        ms(command) * 1e3,
        placed.len()
    );
    println!(
        "frame, device-resident      {:9.1} ms  (evaluate {} samples, {} per segment, draw, read back)",
        ms(resident) * 1e3,
        layout.len(),
        o.samples
    );
    println!(
        "  the same by {:<9}        {:9.1} ms  {:5.2}x the resident frame, by {} (strokes cover the picture {:.0} times over)",
        format!("{other:?}").to_lowercase(),
        ms(resident_other) * 1e3,
        ratio(resident_other, resident).median,
        format!("{chosen:?}").to_lowercase(),
        cover
    );
    println!(
        "frame, CPU eval + upload    {:9.1} ms  {:5.2}x the resident frame (±{:.0} %)",
        ms(uploaded) * 1e3,
        vs_upload.median,
        100.0 * vs_upload.spread
    );
    println!(
        "  their samples alone: resident {:.1} ms, CPU eval + upload {:.1} ms, {:.2}x (±{:.0} %)",
        ms(resident_samples) * 1e3,
        ms(uploaded_samples) * 1e3,
        samples_vs_upload.median,
        100.0 * samples_vs_upload.spread
    );
    println!(
        "tiny-skia, {threads} threads        {:9.1} ms  {:5.1}x the resident frame, {:5.1}x hermite render end to end (±{:.0} %)",
        ms(skia) * 1e3,
        vs_skia.median,
        command_vs_skia.median,
        100.0 * command_vs_skia.spread
    );
    Ok(ExitCode::SUCCESS)
}
