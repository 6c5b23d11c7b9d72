//! The default mode: per backend the solve, the kernel against its ceiling and the run
//! end to end ([`Figures`]), measured, printed as tables or as JSON lines.

use std::time::{Duration, Instant};

use hermite::gpu::Kernel;
use hermite::{ChunkOut, Curves, Derivatives, Layout, Result, Sampling};

use crate::cli::random;
use hermite::testing::report::{Adapter, Host, VERSION};

use super::measure::{Ratio, gpu, interleaved, median, middle, store_loop, time};
use super::options::{Backends, Options};

/// The batch measured, common to both backends.
#[derive(Debug, Clone, serde::Serialize)]
pub(super) struct BatchFigures {
    pub(super) splines: usize,
    pub(super) points: usize,
    pub(super) samples_per_segment: u32,
    pub(super) dim: usize,
    pub(super) samples: usize,
    pub(super) output_bytes: usize,
    /// Runs per figure (the medians of as many interleaved runs).
    pub(super) runs: usize,
    /// `--chunk-mib`, if given.
    pub(super) chunk_mib: Option<u64>,
}

/// The slope solve, common to both backends.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub(super) struct SolveFigures {
    /// The solve reusing the memory of the previous result (steady state).
    pub(super) solve_s: f64,
    pub(super) solve_knots_per_s: f64,
    /// The solve into freshly allocated memory (page faults included).
    pub(super) solve_fresh_memory_s: f64,
    pub(super) solve_fresh_memory_knots_per_s: f64,
}

/// What only the CPU backend has.
#[derive(Debug, Clone, serde::Serialize)]
pub(super) struct CpuOnly {
    /// The same evaluation into freshly allocated memory (page faults included).
    pub(super) fresh_memory_samples_per_s: f64,
}

/// What only the GPU backend has.
#[derive(Debug, Clone, serde::Serialize)]
pub(super) struct GpuOnly {
    pub(super) adapter: Adapter,
    /// `tiles` or `lanes`.
    pub(super) kernel_shape: String,
    /// `mapped` or `staging`.
    pub(super) transfer: String,
    /// The store-only kernel: same output, same dispatch shape, same chunks.
    pub(super) gpu_store_ceiling_samples_per_s: f64,
    /// Whether the device timed the kernels too (`TIMESTAMP_QUERY`); when it did not, the
    /// `device_` figures are null.
    pub(super) timestamps: bool,
    /// The kernel and the store-only kernel on the device's clock (pass start to end).
    pub(super) device_kernel_s: Option<f64>,
    pub(super) device_kernel_samples_per_s: Option<f64>,
    pub(super) device_store_ceiling_s: Option<f64>,
    pub(super) device_kernel_fraction_of_ceiling: Option<f64>,
    pub(super) device_kernel_fraction_of_ceiling_spread: Option<f64>,
    /// Packing control data into f32 tables and handing them to the device.
    pub(super) upload_s: f64,
    /// Of which packing.
    pub(super) pack_s: f64,
    /// Time the CPU spent waiting for the device (the rest overlaps).
    pub(super) wait_s: f64,
    pub(super) readback_s: f64,
    /// The output bytes of the largest chunk.
    pub(super) chunk_bytes: u64,
}

/// What one backend alone reports, beside the figures both have.
#[derive(Debug, Clone, serde::Serialize)]
#[serde(untagged)]
pub(super) enum BackendOnly {
    Cpu(CpuOnly),
    Gpu(Box<GpuOnly>),
}

/// The figures of one backend: the kernel (the GPU kernel alone, or the CPU evaluation into
/// touched memory) and end to end (solve + evaluate into the caller's memory) against the
/// backend's ceiling (the store-only kernel, or the CPU store loop).
#[derive(Debug, Clone, serde::Serialize)]
pub(super) struct Figures {
    /// "cpu" or "gpu".
    pub(super) backend: &'static str,
    pub(super) hermite_version: &'static str,
    /// The machine (lavapipe's speed is its CPU's).
    pub(super) host: Host,
    /// What ran it: the adapter, or the CPU's thread count.
    pub(super) device: String,
    #[serde(flatten)]
    pub(super) batch: BatchFigures,
    #[serde(flatten)]
    pub(super) solve: SolveFigures,
    /// The plain CPU store loop into touched memory (measured once per run of bench).
    pub(super) cpu_store_ceiling_samples_per_s: f64,
    pub(super) kernel_s: f64,
    pub(super) kernel_samples_per_s: f64,
    pub(super) end_to_end_s: f64,
    pub(super) end_to_end_samples_per_s: f64,
    pub(super) end_to_end_gb_per_s: f64,
    /// Medians of the runs' ratios of the ceiling's time to the kernel's (and to end to
    /// end), with their spreads: half the interquartile range over the median.
    pub(super) kernel_fraction_of_ceiling: f64,
    pub(super) kernel_fraction_of_ceiling_spread: f64,
    pub(super) end_to_end_fraction_of_ceiling: f64,
    pub(super) end_to_end_fraction_of_ceiling_spread: f64,
    pub(super) chunks: usize,
    #[serde(flatten)]
    pub(super) only: BackendOnly,
}

/// The batch, its solve timings and a touched output buffer, shared by both backends.
pub(super) struct Setup {
    pub(super) batch: hermite::Batch,
    pub(super) curves: Curves,
    pub(super) layout: Layout,
    pub(super) out: Vec<f32>,
    pub(super) spare: Vec<f64>,
    pub(super) figures: BatchFigures,
    pub(super) solve: SolveFigures,
}

impl Setup {
    pub(super) fn new(o: &Options) -> Result<Self> {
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
    pub(super) fn solve_again(&mut self) -> (Curves, Duration) {
        let b = self.batch.clone();
        let t = Instant::now();
        let c = hermite::solve_reusing(b, std::mem::take(&mut self.spare));
        let d = t.elapsed();
        (c, d)
    }

    pub(super) fn give_back(&mut self, c: Curves) {
        self.spare = c.into_spare();
    }

    pub(super) fn rate(&self, d: Duration) -> f64 {
        self.layout.len() as f64 / d.as_secs_f64()
    }

    /// The figures every backend has, from the runs' times: the CPU store loop, the
    /// backend's ceiling, its kernel and end to end.
    pub(super) fn figures(
        &self,
        backend: &'static str,
        device: String,
        cpu_ceiling: Duration,
        [ceiling, kernel, e2e]: &[Vec<Duration>; 3],
        chunks: usize,
        only: BackendOnly,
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
pub(super) fn cpu_figures(o: &Options, setup: &mut Setup) -> Result<(Duration, Option<Figures>)> {
    if o.backend == Backends::Gpu {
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
    let only = BackendOnly::Cpu(CpuOnly {
        fresh_memory_samples_per_s: setup.rate(fresh),
    });
    let device = format!("{} threads", rayon::current_num_threads());
    let ceiling = middle(&times[0]);
    let f = setup.figures("cpu", device, ceiling, &times, 1, only);
    Ok((ceiling, Some(f)))
}

/// The store-only kernel, the kernel and the GPU end to end, interleaved.
pub(super) fn gpu_figures(
    o: &Options,
    setup: &mut Setup,
    cpu_ceiling: Duration,
) -> Result<Figures> {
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
    let only = BackendOnly::Gpu(Box::new(GpuOnly {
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

/// The figures of each backend `o` asks for.
pub(super) fn measure(o: &Options) -> Result<Vec<Figures>> {
    let mut setup = Setup::new(o)?;
    let (cpu_ceiling, cpu) = cpu_figures(o, &mut setup)?;
    let mut results: Vec<Figures> = cpu.into_iter().collect();
    if o.backend != Backends::Cpu {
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

pub(super) fn print_table(f: &Figures) {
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
        BackendOnly::Gpu(g) => Some(g),
        BackendOnly::Cpu(_) => None,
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
        BackendOnly::Cpu(c) => println!(
            "evaluate (fresh memory, page faults included)    {}",
            m(c.fresh_memory_samples_per_s)
        ),
        BackendOnly::Gpu(g) => println!(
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
