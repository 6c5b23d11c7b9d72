//! `hermite render INPUT -o OUT.png`: the splines drawn on the GPU from samples that stay
//! on the device, read back once, or by the CPU renderer where no adapter opens (or
//! `--backend cpu`), and written as an RGBA8 PNG (DESIGN.md §3, Render).

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use hermite::gpu::render::{self, Picture, Style};
use hermite::{Error, Result, Sampling};

/// Options of `hermite render`.
#[derive(Debug, clap::Args)]
pub struct Options {
    /// Input file: .json, .csv or .npy, or - for standard input.
    input: String,
    /// The PNG to write.
    #[arg(short, long)]
    output: PathBuf,
    /// Picture size in pixels, WIDTHxHEIGHT.
    #[arg(long, value_name = "WxH", default_value = "1024x1024", value_parser = parse_size)]
    size: [u32; 2],
    /// Stroke width in pixels.
    #[arg(long, value_name = "PX", default_value_t = render::LINE_WIDTH, allow_negative_numbers = true)]
    line_width: f32,
    /// Samples per segment, instead of sampling within a quarter pixel of the curve.
    #[arg(long, conflicts_with = "tolerance")]
    samples: Option<u32>,
    /// Sample within this distance of the curve, in the points' units (default: a
    /// quarter pixel).
    #[arg(long, value_name = "T", allow_negative_numbers = true)]
    tolerance: Option<f64>,
    /// The rasteriser: tiles where the strokes cover the picture many times over, else
    /// triangles (auto); or either.
    #[arg(long, value_enum, default_value = "auto")]
    raster: Raster,
    /// Where to draw: auto takes a GPU adapter (software ones included) and draws on the
    /// CPU when none opens.
    #[arg(long, value_enum, default_value = "auto")]
    backend: Backend,
}

/// `--backend` of `render`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Backend {
    /// A GPU adapter, software ones included, else the CPU renderer (with a notice).
    Auto,
    /// A GPU adapter; an error when there is none.
    Gpu,
    /// The CPU renderer, the tile rasteriser's twin.
    Cpu,
}

/// `--raster`: [`render::Method`].
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum Raster {
    /// Tiles where the strokes cover the picture 40 times over or more, else triangles.
    Auto,
    /// Two triangles per polyline segment, blended by the GPU's rasteriser.
    Triangles,
    /// The compute rasteriser: segments binned into tiles, pixels composited front to back.
    Tiles,
}

impl From<Raster> for render::Method {
    fn from(r: Raster) -> Self {
        match r {
            Raster::Auto => render::Method::Auto,
            Raster::Triangles => render::Method::Triangles,
            Raster::Tiles => render::Method::Tiles,
        }
    }
}

/// `WxH`, each side a whole number (0 is refused later, with the device's limit).
pub fn parse_size(text: &str) -> std::result::Result<[u32; 2], String> {
    let (w, h) = text
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("{text:?}: expected WIDTHxHEIGHT, e.g. 1024x1024"))?;
    let side = |s: &str| {
        s.trim()
            .parse::<u32>()
            .map_err(|e| format!("{text:?}: {s:?} is not a size in pixels ({e})"))
    };
    Ok([side(w)?, side(h)?])
}

/// The GPU, or an error saying that drawing on the GPU needs one and how to get a software
/// one.
pub fn open_gpu() -> Result<hermite::gpu::Gpu> {
    super::open_gpu().map_err(|e| match e {
        Error::NoAdapter(why) => Error::Invalid(format!(
            "--backend gpu draws on the GPU and no GPU adapter was found{why}; install a \
             Vulkan driver (for a software one: apt-get install mesa-vulkan-drivers)"
        )),
        e => e,
    })
}

/// Runs `hermite render`.
pub fn run(o: &Options) -> Result<ExitCode> {
    let mut picture = Picture::DEFAULT
        .with_style(Style::DEFAULT.with_line_width(o.line_width)?)
        .with_size(o.size)?
        .with_method(o.raster.into());
    match (o.samples, o.tolerance) {
        (Some(s), _) => picture = picture.with_sampling(Sampling::per_segment(s))?,
        (None, Some(t)) => picture = picture.with_sampling(Sampling::Tolerance(t))?,
        (None, None) => {}
    }
    let started = Instant::now();
    hermite::io::refuse_overwriting_inputs(
        &hermite::io::files_read(Path::new(&o.input)),
        std::slice::from_ref(&o.output),
    )?;
    // The output first: an unwritable path is an error before any work.
    let file = hermite::io::AtomicFile::create(&o.output)?;
    // The draw is one call into the library: the spinner names the step and its time.
    let step = super::progress::spinner(format!("reading {}", o.input), true);
    let batch = hermite::io::read_input(&o.input, &Default::default())?;
    if batch.is_empty() {
        // A blank picture on either backend: most likely not what was meant.
        return Err(Error::Invalid(format!("{}: no splines to draw", o.input)));
    }
    step.set_message(format!("solving {} splines", batch.len()));
    let curves = hermite::solve(batch);
    let gpu = match o.backend {
        Backend::Cpu => None,
        Backend::Gpu => {
            step.set_message("opening the GPU");
            Some(open_gpu()?)
        }
        Backend::Auto => {
            step.set_message("opening the GPU");
            match super::open_gpu() {
                Ok(gpu) => Some(gpu),
                Err(e @ (Error::NoAdapter(_) | Error::Gpu { .. })) => {
                    let why = match e {
                        Error::NoAdapter(why) => format!("no GPU adapter{why}"),
                        e => format!("no GPU ({e})"),
                    };
                    step.suspend(|| {
                        eprintln!(
                            "hermite: {why}; drawing on the CPU (--backend gpu makes this an error)"
                        )
                    });
                    None
                }
                Err(e) => return Err(e),
            }
        }
    };
    let most = hermite::gpu::CPU_ADAPTER_MAX_SAMPLES;
    if let Some(gpu) = &gpu
        && let Some(&Sampling::PerSegment(per)) = picture.sampling()
        && per > most
        && gpu.info().device_type == wgpu::DeviceType::Cpu
    {
        // The library's advice is the command's --backend cpu, which render does not take.
        return Err(Error::Invalid(format!(
            "--samples {per}: a CPU adapter ({}) draws at most {most} samples per segment; \
             give --samples {most} or fewer, or --tolerance",
            gpu.info().name
        )));
    }
    let (image, on) = match &gpu {
        Some(gpu) => {
            step.set_message(format!("drawing {} splines on the GPU", curves.len()));
            (render::render(gpu, &curves, &picture)?, gpu.describe())
        }
        None => {
            step.set_message(format!("drawing {} splines on the CPU", curves.len()));
            let image = hermite::render::cpu::render(&curves, &picture)?;
            (
                image,
                format!("the CPU ({} threads)", rayon::current_num_threads()),
            )
        }
    };
    step.set_message(format!("writing {}", o.output.display()));
    hermite::io::png::write_into(file, image.width, image.height, &image.rgba)?;
    drop(step);
    if super::progress::quiet() {
        return Ok(ExitCode::SUCCESS);
    }
    eprintln!(
        "hermite: {} splines drawn {}x{} on {} in {:.3} s -> {}",
        curves.len(),
        image.width,
        image.height,
        on,
        started.elapsed().as_secs_f64(),
        o.output.display()
    );
    Ok(ExitCode::SUCCESS)
}
