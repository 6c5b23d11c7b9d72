//! `hermite render`, `gpu::render` and `render::cpu`: the GPU's and the CPU renderer's
//! pictures against an independent one — tiny-skia stroking the splines' exact Bézier
//! segments at the same size, width and colours — and against each other, for the
//! five-point example, closed periodic curves, near-degenerate and very small curves, 1-D
//! graphs and thick lines; no golden file made by the code under test. And the command's
//! errors: one line, exit 2, no output file, on either backend, and its pictures without
//! an adapter.

mod common;

use hermite::testing::skia;

use std::path::Path;

use common::random::Rng;
use hermite::gpu::Gpu;
use hermite::gpu::render::{self, Image, Method, Palette, Picture, Style};
use hermite::render::cpu;
use hermite::{Batch, Curves, End, Knots, Sampling};

/// A pixel differs when a channel differs by more than this (of 255): a quarter of full
/// scale. Edge pixels legitimately differ a little between analytic coverage (a box
/// filter of the distance) and tiny-skia's supersampling, and by the quarter pixel the
/// polyline may stray from the curve (tiny-skia's own flattening strays too), which at an
/// edge moves a channel by up to about 64.
const THRESHOLD: u8 = 64;

/// At most this fraction of the stroked pixels may differ. The placement walks each piece
/// up to 0.98 of the tolerance, so on the periodic loop at a quarter pixel 1.7 % of its
/// stroked pixels differ by more than [`THRESHOLD`] (0.5 % when pieces sat well under the
/// tolerance); a missing piece or a wrong join differs on far more.
const MOST: f64 = 0.025;

/// Pixels that differ (over [`THRESHOLD`]) and pixels stroked (not white, in either).
fn difference(gpu: &Image, reference: &tiny_skia::Pixmap) -> (usize, usize) {
    assert_eq!(
        (gpu.width, gpu.height),
        (reference.width(), reference.height())
    );
    let (mut bad, mut stroked) = (0, 0);
    for (a, b) in gpu
        .rgba
        .chunks_exact(4)
        .zip(reference.data().chunks_exact(4))
    {
        let ink = |p: &[u8]| p[..3].iter().any(|&c| c < 250);
        if ink(a) || ink(b) {
            stroked += 1;
        }
        if a.iter().zip(b).any(|(x, y)| x.abs_diff(*y) > THRESHOLD) {
            bad += 1;
        }
    }
    (bad, stroked)
}

/// The CPU renderer's picture against the GPU's tiles', whose arithmetic it shares: at
/// most [`SHARED_MOST`] of the stroked pixels may differ by more than [`SHARED`] levels in a
/// channel (the f32 placement on the device and the CPU's f64 one, which round a few
/// samples differently, and the device's fused multiply-adds).
const SHARED: u8 = 2;
const SHARED_MOST: f64 = 0.005;

/// Pixels that differ by more than `threshold` in a channel, and pixels stroked in either.
fn differ(a: &Image, b: &Image, threshold: u8) -> (usize, usize) {
    assert_eq!((a.width, a.height), (b.width, b.height));
    let ink = |p: &[u8]| p[..3].iter().any(|&c| c < 250);
    let (mut bad, mut stroked) = (0, 0);
    for (p, q) in a.rgba.chunks_exact(4).zip(b.rgba.chunks_exact(4)) {
        stroked += usize::from(ink(p) || ink(q));
        bad += usize::from(p.iter().zip(q).any(|(x, y)| x.abs_diff(*y) > threshold));
    }
    (bad, stroked)
}

/// Draws `curves` as `picture` says on the CPU, and on the GPU (where there is one) by
/// triangles and by tiles, and with tiny-skia: each picture against tiny-skia's, and the
/// CPU's against each GPU one (against tiles by the shared arithmetic's measure, against
/// triangles, blended in 8 bits stroke after stroke, by tiny-skia's).
fn compare(gpu: Option<&Gpu>, curves: &Curves, picture: &Picture, what: &str) {
    let mine = cpu::render(curves, picture).unwrap_or_else(|e| panic!("{what}, CPU: {e}"));
    against_skia(&mine, curves, picture, &format!("{what}, CPU"));
    let Some(gpu) = gpu else { return };
    for method in [Method::Triangles, Method::Tiles] {
        let picture = picture.clone().with_method(method);
        let what = format!("{what}, {method:?}");
        let image = compare_one(gpu, curves, &picture, &what);
        cpu_against_gpu(&mine, &image, method == Method::Tiles, &what);
    }
}

/// The CPU's picture `mine` against the GPU's `image`, drawn by `method`.
/// `shared`: by the tiles' shared arithmetic's measure; else by tiny-skia's (triangles, and
/// tiles in chunks that cut splines, which composite a spline twice at the cut).
fn cpu_against_gpu(mine: &Image, image: &Image, shared: bool, what: &str) {
    let (threshold, most) = if shared {
        (SHARED, SHARED_MOST)
    } else {
        (THRESHOLD, MOST)
    };
    let (bad, stroked) = differ(mine, image, threshold);
    eprintln!(
        "{what}: CPU against GPU, {bad} of {stroked} stroked pixels differ by more than {threshold}"
    );
    assert!(stroked > 0, "{what}: nothing drawn");
    assert!(
        (bad as f64) < most * stroked as f64,
        "{what}: the CPU's and the GPU's pictures: {bad} of {stroked} stroked pixels differ by more than {threshold}"
    );
}

/// The GPU's picture against tiny-skia's: the picture.
fn compare_one(gpu: &Gpu, curves: &Curves, picture: &Picture, what: &str) -> Image {
    let image = render::render(gpu, curves, picture).unwrap_or_else(|e| panic!("{what}: {e}"));
    against_skia(&image, curves, picture, what);
    image
}

fn against_skia(image: &Image, curves: &Curves, picture: &Picture, what: &str) {
    let view = render::view_of(curves, picture.size());
    let reference = skia::draw(curves, &view, picture.style(), 1);
    let (bad, stroked) = difference(image, &reference);
    let ink = |d: &[u8]| d.iter().map(|&v| 255.0 - f64::from(v)).sum::<f64>();
    let ratio = ink(&image.rgba) / ink(reference.data());
    eprintln!("{what}: {bad} of {stroked} stroked pixels differ; ink ratio {ratio:.4}");
    // The same amount of ink overall, give or take: the same width, the same coverage at
    // the edges. (Strokes under a pixel differ most: tiny-skia draws them as hairlines
    // with their coverage scaled by the width, 15 % less ink at 0.7 px than the box filter.)
    assert!((ratio - 1.0).abs() < 0.2, "{what}: ink ratio {ratio}");
    assert!(stroked > 0, "{what}: nothing drawn");
    assert!(
        (bad as f64) < MOST * stroked as f64,
        "{what}: {bad} of {stroked} stroked pixels differ by more than {THRESHOLD}"
    );
}

/// The README's example: the five-point spline, a periodic chordal loop, a clamped
/// spline and explicit tangents.
const SEED: &str = r#"{"splines": [
  {"points": [[0, 0], [1, 2], [3, 3], [6, 3], [8, 0]]},
  {"points": [[0, 0], [1, 1], [2, 0]], "end": "periodic", "knots": "chordal"},
  {"points": [[0, 0], [1, 1], [4, 0]], "end": "clamped", "start_tangent": [1, 0], "end_tangent": [0, -1]},
  {"points": [[0, 0], [1, 0]], "tangents": [[0, 1], [0, -1]], "knots": [0, 2]}
]}"#;

fn seed() -> Curves {
    hermite::solve(hermite::io::json::parse(SEED, &Default::default()).unwrap())
}

/// Closed curves: periodic splines of 3 to 9 points around random centres.
fn periodic() -> Curves {
    let mut rng = Rng::new(5);
    let mut batch = Batch::new(2).unwrap();
    for _ in 0..12 {
        let n = rng.int(3, 9);
        let (cx, cy, r) = (
            rng.uniform(-5.0, 5.0),
            rng.uniform(-5.0, 5.0),
            rng.uniform(0.3, 3.0),
        );
        let points: Vec<f64> = (0..n)
            .flat_map(|i| {
                let a = std::f64::consts::TAU * (i as f64 + rng.uniform(0.0, 0.5)) / n as f64;
                let rr = r * rng.uniform(0.6, 1.0);
                [cx + rr * a.cos(), cy + rr * a.sin()]
            })
            .collect();
        let knots = if n.is_multiple_of(2) {
            Knots::Chordal
        } else {
            Knots::Uniform
        };
        batch.push(&points, End::Periodic, &knots).unwrap();
    }
    hermite::solve(batch)
}

/// A large curve that sets the box, and curves a pixel or less across, nearly coincident
/// points, a cusp and a straight line.
fn degenerate() -> Curves {
    let mut batch = Batch::new(2).unwrap();
    let knots = Knots::Uniform;
    batch
        .push(&[0.0, 0.0, 40.0, 90.0, 100.0, 100.0], End::Natural, &knots)
        .unwrap();
    // About 0.4 px and 2 px across at this scale (100 units over about 360 px).
    batch
        .push(
            &[50.0, 20.0, 50.1, 20.05, 50.05, 20.12],
            End::Natural,
            &knots,
        )
        .unwrap();
    batch
        .push(
            &[70.0, 10.0, 70.3, 10.4, 70.6, 10.0, 70.2, 9.8],
            End::Periodic,
            &knots,
        )
        .unwrap();
    // Nearly coincident points inside a normal spline.
    batch
        .push(
            &[10.0, 60.0, 20.0, 70.0, 20.0 + 1e-7, 70.0 + 1e-7, 30.0, 60.0],
            End::Natural,
            &knots,
        )
        .unwrap();
    // A cusp: explicit zero tangents at a corner.
    batch
        .push(
            &[60.0, 60.0, 75.0, 85.0, 90.0, 60.0],
            End::Tangents(vec![10.0, 0.0, 0.0, 0.0, 10.0, 0.0]),
            &knots,
        )
        .unwrap();
    batch
        .push(&[5.0, 95.0, 95.0, 5.0], End::Natural, &knots)
        .unwrap();
    hermite::solve(batch)
}

/// 1-D splines, drawn as graphs (t, x): explicit knots over [0, 10], values in [0, 6].
fn graphs() -> Curves {
    let mut rng = Rng::new(9);
    let mut batch = Batch::new(1).unwrap();
    for i in 0..6 {
        let n = rng.int(3, 12);
        let mut t: Vec<f64> = (0..n).map(|j| 10.0 * j as f64 / (n - 1) as f64).collect();
        for x in &mut t[1..n - 1] {
            *x += rng.uniform(-0.3, 0.3) * 10.0 / n as f64;
        }
        let values: Vec<f64> = (0..n).map(|_| rng.uniform(0.0, 6.0)).collect();
        let end = [End::Natural, End::NotAKnot, End::Pchip][i % 3].clone();
        batch.push(&values, end, &Knots::Explicit(t)).unwrap();
    }
    hermite::solve(batch)
}

#[test]
fn the_five_point_example_matches_tiny_skia() {
    let gpu = common::gpu();
    let gpu = gpu.as_ref();
    let picture = Picture::DEFAULT.with_size([400, 300]).unwrap();
    compare(gpu, &seed(), &picture, "seed, quarter-pixel tolerance");
    let per_segment = picture.with_sampling(Sampling::per_segment(64)).unwrap();
    compare(gpu, &seed(), &per_segment, "seed, 64 samples per segment");
}

#[test]
fn closed_small_degenerate_and_thick_curves_match_tiny_skia() {
    let gpu = common::gpu();
    let gpu = gpu.as_ref();
    let picture = Picture::DEFAULT.with_size([360, 400]).unwrap();
    compare(gpu, &periodic(), &picture, "periodic");
    compare(gpu, &degenerate(), &picture, "near-degenerate and small");
    let thick = picture
        .clone()
        .with_style(Style::DEFAULT.with_line_width(7.0).unwrap());
    compare(gpu, &periodic(), &thick, "periodic, 7 px");
    let thin = picture
        .clone()
        .with_style(Style::DEFAULT.with_line_width(0.7).unwrap());
    compare(gpu, &periodic(), &thin, "periodic, 0.7 px");
    let solid = Palette::Solid([0.1, 0.3, 0.8, 0.6]);
    let translucent = picture.with_style(Style::DEFAULT.with_palette(solid));
    compare(gpu, &degenerate(), &translucent, "one translucent colour");
}

#[test]
fn graphs_of_one_dimensional_splines_match_tiny_skia() {
    let gpu = common::gpu();
    let gpu = gpu.as_ref();
    let picture = Picture::DEFAULT.with_size([500, 320]).unwrap();
    compare(gpu, &graphs(), &picture, "1-D graphs");
}

/// A dense batch (about 30 strokes over each pixel) by tiles, with every binding capped
/// at 1 MiB so that the batch takes several chunks of pieces, the picture several bands
/// of rows and the tiles' lists several slices: the same picture as in one pass, and as
/// tiny-skia's.
#[test]
fn tiles_in_chunks_bands_and_slices_match_one_pass_and_tiny_skia() {
    let gpu = common::gpu();
    let curves = hermite::solve(common::random::uniform(2, 800, 16, 7));
    let picture = Picture::DEFAULT
        .with_size([400, 400])
        .and_then(|p| p.with_sampling(Sampling::per_segment(16)))
        .unwrap()
        .with_method(Method::Tiles);
    let mine = cpu::render(&curves, &picture).unwrap();
    // The CPU renderer in chunks of about 1000 pieces and bands of one row of tiles: the
    // same bytes (its chunks end at splines).
    let samples = hermite::cpu::evaluate(
        &curves,
        &Sampling::per_segment(16),
        hermite::Derivatives::None,
    )
    .unwrap();
    let view = render::view_of(&curves, [400, 400]);
    let style = Style::DEFAULT;
    let cut = cpu::draw_in_parts(&curves, samples, &view, &style, 1000, 1).unwrap();
    assert!(cut == mine, "the CPU's picture in chunks and bands differs");
    // The same picture sampled within a quarter pixel, as tiny-skia's is drawn.
    let skia = Picture::DEFAULT
        .with_size([400, 400])
        .unwrap()
        .with_method(Method::Tiles);
    let placed = cpu::render(&curves, &skia).unwrap();
    against_skia(&placed, &curves, &skia, "800 splines, CPU");
    let Some(gpu) = gpu else { return };
    let whole = render::render(&gpu, &curves, &picture).unwrap();
    let parts = render::render(&common::capped(&gpu, Some(1 << 20)), &curves, &picture).unwrap();
    let (differ, _) = differ(&whole, &parts, THRESHOLD);
    // Only where a spline is cut between chunks or slices is it composited twice.
    assert!(
        differ * 1000 < whole.rgba.len() / 4,
        "{differ} pixels differ"
    );
    cpu_against_gpu(&mine, &whole, true, "800 splines, tiles in one pass");
    cpu_against_gpu(&mine, &parts, false, "800 splines, tiles in parts");
    let image = compare_one(&gpu, &curves, &skia, "800 splines");
    cpu_against_gpu(&placed, &image, true, "800 splines within 1/4 px");
    let gpu = common::capped(&gpu, Some(1 << 20));
    compare_one(&gpu, &curves, &skia, "800 splines, 1 MiB bindings");
}

/// Pieces hundreds of pixels long cross many tiles each: a bin block of the usual size
/// runs past its loop budget and the chunk is binned again in blocks sized for the worst
/// case; in bindings capped small, lists that overflow one halve their chunk. Straight
/// splines (two points each, across the picture) sampled once a segment, so
/// that the polyline is the curve, drawn 24 px wide.
#[test]
fn long_pieces_are_binned_again_and_match_tiny_skia() {
    let gpu = common::gpu();
    let mut rng = Rng::new(11);
    let mut batch = Batch::new(2).unwrap();
    for _ in 0..6000 {
        let points = [-1.0, rng.uniform(-1.0, 1.0), 1.0, rng.uniform(-1.0, 1.0)];
        batch.push(&points, End::Natural, &Knots::Uniform).unwrap();
    }
    let picture = Picture::DEFAULT
        .with_sampling(Sampling::per_segment(1))
        .unwrap()
        .with_style(Style::DEFAULT.with_line_width(24.0).unwrap());
    let curves = hermite::solve(batch);
    compare(gpu.as_ref(), &curves, &picture, "6 000 long lines");
    let tiles = picture.with_method(Method::Tiles);
    // Bindings of 512 KiB: 32 bands of rows.
    let banded = gpu.as_ref().map(|gpu| {
        let gpu = common::capped(gpu, Some(512 << 10));
        compare_one(&gpu, &curves, &tiles, "6 000 long lines, 512 KiB bindings");
        gpu
    });
    // Lines 64 px wide in 1 MiB bindings: a chunk's lists overflow one binding and the
    // chunk is halved until they fit. (Three points on a line, equally spaced: a straight
    // spline of two segments.)
    let mut batch = Batch::new(2).unwrap();
    for _ in 0..30_000 {
        let (a, b) = (
            [-1.0, rng.uniform(-1.0, 1.0)],
            [1.0, rng.uniform(-1.0, 1.0)],
        );
        let points = [a[0], a[1], 0.0, 0.5 * (a[1] + b[1]), b[0], b[1]];
        batch.push(&points, End::Natural, &Knots::Uniform).unwrap();
    }
    let wide = tiles
        .with_size([256, 256])
        .unwrap()
        .with_style(Style::DEFAULT.with_line_width(64.0).unwrap());
    let curves = hermite::solve(batch);
    let mine = cpu::render(&curves, &wide).unwrap();
    against_skia(&mine, &curves, &wide, "30 000 lines 64 px wide, CPU");
    let Some(gpu) = banded else { return };
    let gpu = common::capped(&gpu, Some(1 << 20));
    let what = "30 000 lines 64 px wide, 1 MiB bindings";
    let image = compare_one(&gpu, &curves, &wide, what);
    cpu_against_gpu(&mine, &image, false, what);
}

/// Many splines in one draw: no segment joins the end of one spline to the start of the
/// next (those would cross the picture), whatever the dimension's stride.
#[test]
fn no_segment_joins_two_splines() {
    let gpu = common::gpu();
    let gpu = gpu.as_ref();
    for dim in [2, 3, 4] {
        let mut rng = Rng::new(dim as u64);
        let mut batch = Batch::new(dim).unwrap();
        // Short splines scattered over the box: a joining segment would be long.
        for _ in 0..200 {
            let (cx, cy) = (rng.uniform(0.0, 100.0), rng.uniform(0.0, 100.0));
            let points: Vec<f64> = (0..4)
                .flat_map(|_| {
                    let mut p = vec![cx + rng.uniform(-1.0, 1.0), cy + rng.uniform(-1.0, 1.0)];
                    p.extend((2..dim).map(|_| rng.uniform(-50.0, 50.0)));
                    p
                })
                .collect();
            batch.push(&points, End::Natural, &Knots::Uniform).unwrap();
        }
        let picture = Picture::DEFAULT
            .with_size([300, 300])
            .and_then(|p| p.with_sampling(Sampling::per_segment(8)))
            .unwrap();
        compare(
            gpu,
            &hermite::solve(batch),
            &picture,
            &format!("200 splines, dim {dim}"),
        );
    }
}

/// Runs the binary in `dir`.
fn hermite(dir: &Path, args: &[&str], envs: &[(&str, &str)]) -> std::process::Output {
    std::fs::create_dir_all("/tmp/xdg").ok();
    let mut command = std::process::Command::new(env!("CARGO_BIN_EXE_hermite"));
    command
        .current_dir(dir)
        .env("XDG_RUNTIME_DIR", "/tmp/xdg")
        .args(args);
    for (k, v) in envs {
        command.env(k, v);
    }
    command.output().expect("hermite runs")
}

/// Reads a PNG back with the `png` crate: (width, height, RGBA8).
fn read_png(path: &Path) -> (u32, u32, Vec<u8>) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgba, "RGBA");
    assert_eq!(info.bit_depth, png::BitDepth::Eight, "8 bits");
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

/// The command: an RGBA8 PNG of the asked size, the same picture as tiny-skia's.
#[test]
fn the_command_writes_the_picture() {
    let Some(_gpu) = common::gpu() else { return };
    let dir = common::temp_dir();
    std::fs::write(dir.path().join("in.json"), SEED).unwrap();
    let o = hermite(
        dir.path(),
        &[
            "render",
            "in.json",
            "-o",
            "out.png",
            "--size",
            "320x200",
            "--line-width",
            "2",
        ],
        &[],
    );
    common::assert_success(&o, "render");
    let (width, height, rgba) = read_png(&dir.path().join("out.png"));
    assert_eq!((width, height), (320, 200));
    let curves = seed();
    let style = Style::DEFAULT.with_line_width(2.0).unwrap();
    let reference = skia::draw(&curves, &render::view_of(&curves, [320, 200]), &style, 2);
    let (bad, stroked) = difference(
        &Image {
            width,
            height,
            rgba,
        },
        &reference,
    );
    assert!(
        stroked > 500 && (bad as f64) < MOST * stroked as f64,
        "{bad} of {stroked}"
    );
    let left: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left.len(), 2, "only the input and the picture: {left:?}");
}

/// No adapter: the Vulkan loader pointed at no driver.
const NO_ADAPTER: &[(&str, &str)] = &[("VK_ICD_FILENAMES", "/nonexistent")];

/// With no adapter, `render` says once that it draws on the CPU and writes the picture
/// tiny-skia draws, the same bytes as `--backend cpu` where there is one; `demo` writes
/// its picture.
#[test]
fn without_an_adapter_the_command_draws_on_the_cpu() {
    let dir = common::temp_dir();
    std::fs::write(dir.path().join("in.json"), SEED).unwrap();
    let args = ["render", "in.json", "-o", "out.png", "--size", "320x200"];
    let o = hermite(dir.path(), &args, NO_ADAPTER);
    common::assert_success(&o, "render without an adapter");
    let lines = common::stderr_lines(&o);
    assert_eq!(lines.len(), 2, "a notice and the summary: {lines:?}");
    assert!(
        lines[0].contains("no GPU adapter") && lines[0].contains("drawing on the CPU"),
        "{lines:?}"
    );
    assert!(lines[1].contains("on the CPU"), "{lines:?}");
    let (width, height, rgba) = read_png(&dir.path().join("out.png"));
    assert_eq!((width, height), (320, 200));
    let image = Image {
        width,
        height,
        rgba,
    };
    let picture = Picture::DEFAULT.with_size([320, 200]).unwrap();
    against_skia(&image, &seed(), &picture, "render without an adapter");
    // Asked for, with whatever adapter there is: the same picture, and no notice.
    let cpu = [
        "render",
        "in.json",
        "-o",
        "cpu.png",
        "--size",
        "320x200",
        "--backend",
        "cpu",
    ];
    let o = hermite(dir.path(), &cpu, &[]);
    common::assert_success(&o, "render --backend cpu");
    assert_eq!(common::stderr_lines(&o).len(), 1, "the summary only");
    assert!(read_png(&dir.path().join("cpu.png")).2 == image.rgba);
    // The demo's picture, in the temporary folder it is given.
    let o = hermite(
        dir.path(),
        &["demo"],
        &[NO_ADAPTER, &[("TMPDIR", ".")]].concat(),
    );
    common::assert_success(&o, "demo without an adapter");
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("3. The picture"), "{stdout}");
    let (width, height, rgba) = read_png(&dir.path().join("hermite-demo.png"));
    assert_eq!((width, height), (1024, 768));
    let ink = rgba
        .chunks_exact(4)
        .filter(|p| p[..3].iter().any(|&c| c < 250))
        .count();
    assert!(ink > 5000, "the demo's picture has {ink} stroked pixels");
}

/// A bad use: the input and other arguments, environment, what the error says.
type Case = (
    Vec<&'static str>,
    Vec<(&'static str, &'static str)>,
    &'static str,
);

/// Bad uses: one line on standard error naming the problem, exit status 2, no output
/// file (and an existing one keeps its bytes).
#[test]
fn bad_uses_are_one_line_errors_that_write_nothing() {
    let dir = common::temp_dir();
    std::fs::write(dir.path().join("in.json"), SEED).unwrap();
    std::fs::write(dir.path().join("old.png"), "precious").unwrap();
    std::fs::write(dir.path().join("empty.json"), r#"{"splines": []}"#).unwrap();
    let gpu = common::gpu().is_some();
    let mut cases: Vec<Case> = vec![
        (vec!["in.json", "--size", "0x100"], vec![], "size"),
        (vec!["in.json", "--size", "100x0"], vec![], "size"),
        (vec!["in.json", "--line-width", "0"], vec![], "line width"),
        (vec!["in.json", "--line-width", "-2"], vec![], "line width"),
        (vec!["in.json", "--line-width", "NaN"], vec![], "line width"),
        (vec!["in.json", "--samples", "0"], vec![], "samples"),
        (vec!["in.json", "--tolerance", "-1"], vec![], "tolerance"),
        (
            vec!["in.json", "--size", "100000x100"],
            vec![],
            "picture size 100000x100",
        ),
        (
            vec!["in.json", "--size", "100x100000"],
            vec![],
            "picture size 100x100000",
        ),
        (vec!["empty.json"], vec![], "empty.json: no splines to draw"),
        (
            vec!["in.json", "--backend", "gpu"],
            vec![("WGPU_ADAPTER_NAME", "no-such-adapter")],
            "mesa-vulkan-drivers",
        ),
        (
            vec!["in.json", "--backend", "gpu"],
            NO_ADAPTER.to_vec(),
            "mesa-vulkan-drivers",
        ),
    ];
    // Each on the CPU too, asked for and for want of an adapter, but those asking for one.
    let on_cpu: Vec<Case> = cases
        .iter()
        .filter(|(args, _, _)| !args.contains(&"gpu"))
        .flat_map(|(args, envs, expect)| {
            let mut cpu = args.clone();
            cpu.extend(["--backend", "cpu"]);
            [
                (cpu, envs.clone(), *expect),
                (args.clone(), NO_ADAPTER.to_vec(), *expect),
            ]
        })
        .collect();
    if !gpu {
        // Without an adapter the first ones ran on the CPU already.
        cases.retain(|(args, _, _)| args.contains(&"gpu"));
    }
    cases.extend(on_cpu);
    for (args, envs, expect) in &cases {
        for out in ["new.png", "old.png"] {
            let mut all = vec!["render", "-o", out];
            all.extend(args);
            let o = hermite(dir.path(), &all, envs);
            let mut lines = common::stderr_lines(&o);
            // Without an adapter, the notice that the CPU draws comes first where the
            // options were taken before the backend was chosen.
            if envs == NO_ADAPTER && lines.len() == 2 && lines[0].contains("drawing on the CPU") {
                lines.remove(0);
            }
            assert_eq!(o.status.code(), Some(2), "{all:?}: {lines:?}");
            assert_eq!(lines.len(), 1, "{all:?}: {lines:?}");
            assert!(
                lines[0].starts_with("hermite: ") || lines[0].starts_with("error: "),
                "{lines:?}"
            );
            assert!(
                lines[0].to_lowercase().contains(&expect.to_lowercase()),
                "{all:?}: {lines:?}"
            );
            assert!(!dir.path().join("new.png").exists(), "{all:?} wrote a file");
            assert_eq!(
                std::fs::read(dir.path().join("old.png")).unwrap(),
                b"precious"
            );
        }
    }
    if gpu {
        // An output path that cannot be written: a missing folder.
        let o = hermite(
            dir.path(),
            &["render", "in.json", "-o", "no/such/dir/out.png"],
            &[],
        );
        let lines = common::stderr_lines(&o);
        assert_eq!(o.status.code(), Some(2), "{lines:?}");
        assert_eq!(lines.len(), 1, "{lines:?}");
        assert!(lines[0].contains("no/such/dir/out.png"), "{lines:?}");
    }
    let mut left: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    left.sort();
    assert_eq!(
        left,
        ["empty.json", "in.json", "old.png"],
        "nothing else written"
    );
}

/// Options that cannot work are refused when they are built, each with a one-line error:
/// a picture side of 0, a line width that is not positive and finite, a sampling with no
/// samples, a GPU chunk of 0 bytes or a wait bound of zero, and a tile binding cap the
/// device cannot draw with (at `Renderer::new`, not at the draw).
#[test]
fn options_are_refused_when_built() {
    use hermite::gpu::render::{FORMAT, Renderer, RendererOptions};
    use hermite::gpu::{GpuOptions, Transfer};
    let one_line = |r: hermite::Result<()>, what: &str| match r {
        Err(hermite::Error::Invalid(m)) => assert!(!m.contains('\n'), "{what}: {m:?}"),
        other => panic!("{what}: expected Error::Invalid, got {other:?}"),
    };
    one_line(Picture::DEFAULT.with_size([0, 8]).map(drop), "size 0x8");
    for width in [0.0, -1.0, f32::NAN, f32::INFINITY] {
        one_line(
            Style::DEFAULT.with_line_width(width).map(drop),
            "line width",
        );
    }
    let none = Sampling::per_segment(0);
    one_line(Picture::DEFAULT.with_sampling(none).map(drop), "0 samples");
    one_line(
        GpuOptions::DEFAULT.with_max_chunk_bytes(0).map(drop),
        "0 bytes",
    );
    let zero = std::time::Duration::ZERO;
    one_line(
        GpuOptions::DEFAULT.with_wait_bound(zero).map(drop),
        "no wait",
    );
    let Some(gpu) = common::gpu() else { return };
    // The same device with one option changed keeps the others.
    let staging = gpu.options().with_transfer(Transfer::Staging);
    let staged = gpu.share(&staging).unwrap();
    assert_eq!(staged.transfer(), Transfer::Staging);
    assert_eq!(staged.options(), staging);
    let small = RendererOptions::DEFAULT.with_max_binding(64);
    one_line(
        Renderer::new(gpu.device(), FORMAT, &small).map(drop),
        "a 64-byte binding",
    );
    let enough = RendererOptions::DEFAULT.with_max_binding(1 << 20);
    assert!(Renderer::new(gpu.device(), FORMAT, &enough).is_ok());
}
