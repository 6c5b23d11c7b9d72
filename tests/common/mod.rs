//! Shared helpers of the GPU integration tests: opening the adapter (or skipping loudly),
//! comparing samples with the f64 reference and with each other, and driving the binary.
#![allow(
    dead_code,
    reason = "each test crate uses a different subset of these helpers"
)]

use std::path::Path;
use std::process::{Command, Output};

use hermite::check::{F32_TOLERANCE, compare};
use hermite::gpu::{Gpu, GpuOptions, Shape, Transfer};
use hermite::{Batch, Curves, End, Knots, Samples};

pub use hermite::testing::random;

/// The GPU, or `None` (with a loud notice) when there is no adapter. With
/// `HERMITE_REQUIRE_GPU=1` (set by CI) a missing adapter is a failure, not a skip. The
/// environment's options apply (`WGPU_ADAPTER_NAME`, `HERMITE_KERNEL`, ...), as for the
/// command.
pub fn gpu() -> Option<Gpu> {
    let options = GpuOptions::from_env().expect("the environment's GPU options are valid");
    match Gpu::with_options(&options) {
        Ok(gpu) => {
            eprintln!("GPU tests on adapter: {}", gpu.describe());
            Some(gpu)
        }
        Err(e) => {
            if std::env::var("HERMITE_REQUIRE_GPU").is_ok_and(|v| v == "1") {
                panic!("HERMITE_REQUIRE_GPU=1 but no GPU could be opened: {e}");
            }
            eprintln!("SKIPPED: no GPU adapter ({e}); set HERMITE_REQUIRE_GPU=1 to make this fail");
            None
        }
    }
}

/// Every configuration a GPU can evaluate in: both kernel shapes, each over both memory
/// paths where the device maps storage buffers (else the staging path only).
pub fn configurations(gpu: &Gpu) -> Vec<(Shape, Transfer)> {
    let mappable = gpu
        .features()
        .contains(wgpu::Features::MAPPABLE_PRIMARY_BUFFERS);
    let transfers: &[Transfer] = if mappable {
        &[Transfer::Mapped, Transfer::Staging]
    } else {
        &[Transfer::Staging]
    };
    [Shape::Tiles, Shape::Lanes]
        .into_iter()
        .flat_map(|s| transfers.iter().map(move |&t| (s, t)))
        .collect()
}

/// Runs `f` with `gpu`'s device in each of [`configurations`] (its other options kept).
pub fn for_each_configuration(gpu: &Gpu, mut f: impl FnMut(&Gpu, String)) {
    for (shape, transfer) in configurations(gpu) {
        let options = gpu.options().with_shape(shape).with_transfer(transfer);
        let configured = gpu.share(&options).expect("a listed configuration");
        f(
            &configured,
            format!("{shape:?} kernel, {transfer:?} transfer"),
        );
    }
}

/// `gpu`'s device with its options, one output binding capped at `bytes` where given.
pub fn capped(gpu: &Gpu, bytes: Option<u64>) -> Gpu {
    let options = match bytes {
        Some(b) => gpu
            .options()
            .with_max_chunk_bytes(b)
            .expect("a positive cap"),
        None => gpu.options(),
    };
    gpu.share(&options).expect("the same device")
}

/// `gpu`'s device with its options, each wait bounded by `bound`.
pub fn bounded(gpu: &Gpu, bound: std::time::Duration) -> Gpu {
    let options = gpu
        .options()
        .with_wait_bound(bound)
        .expect("a positive bound");
    gpu.share(&options).expect("the same device")
}

/// Asserts that `samples` match the f64 reference of `curves` within [`F32_TOLERANCE`].
pub fn assert_matches_reference(curves: &Curves, samples: &Samples, what: &str) {
    let c = compare(curves, samples).expect("reference fits in memory");
    assert_eq!(
        c.samples,
        samples.len(),
        "{what}: compared {} samples of {}",
        c.samples,
        samples.len()
    );
    assert_eq!(
        c.failures, 0,
        "{what}: {} of {} samples outside tolerance {F32_TOLERANCE:e}; max relative error {:e} \
         (spline {}), max absolute error {:e}",
        c.failures, c.samples, c.max_rel, c.worst_spline, c.max_abs
    );
}

/// Asserts that two f32 evaluations of `curves` have the same layout (dimension, offsets,
/// lengths, derivatives present or not) and differ by at most `tolerance` times each
/// segment's scale.
pub fn assert_agree(curves: &Curves, a: &Samples, b: &Samples, tolerance: f64, what: &str) {
    assert_eq!(a.layout, b.layout, "{what}: layouts differ");
    assert_eq!(
        a.second_derivatives.as_ref().map(Vec::len),
        b.second_derivatives.as_ref().map(Vec::len),
        "{what}: second derivatives differ in presence or length"
    );
    assert_eq!(
        a.points.len(),
        b.points.len(),
        "{what}: point counts differ"
    );
    assert_eq!(
        a.derivatives.as_ref().map(Vec::len),
        b.derivatives.as_ref().map(Vec::len),
        "{what}: derivatives differ in presence or length"
    );
    let dim = curves.dim();
    let (mut worst, mut bad, mut first_bad) = (0.0f64, 0usize, None);
    for s in 0..curves.len() {
        for (i, (k, t)) in a.layout.parameters(curves, s).enumerate() {
            let [scale, dscale, ddscale] =
                hermite::check::sample_scales(curves, &a.layout.sampling, s, k, t);
            let at = (a.layout.offsets[s] + i) * dim;
            let mut check = |x: &[f32], y: &[f32], scale: f64| {
                for c in 0..dim {
                    let (x, y) = (f64::from(x[at + c]), f64::from(y[at + c]));
                    let rel = if x.is_nan() && y.is_nan() {
                        0.0
                    } else {
                        (x - y).abs() / scale
                    };
                    let rel = if rel.is_nan() { f64::INFINITY } else { rel };
                    worst = worst.max(rel);
                    if rel > tolerance {
                        bad += 1;
                        first_bad.get_or_insert((s, i, c, x, y));
                    }
                }
            };
            check(&a.points, &b.points, scale);
            if let (Some(x), Some(y)) = (&a.derivatives, &b.derivatives) {
                check(x, y, dscale);
            }
            if let (Some(x), Some(y)) = (&a.second_derivatives, &b.second_derivatives) {
                check(x, y, ddscale);
            }
        }
    }
    assert_eq!(
        bad, 0,
        "{what}: {bad} values differ by more than {tolerance:e} of their segment's scale \
         (worst {worst:e}); first (spline, sample, coordinate, a, b) = {first_bad:?}"
    );
}

/// The JSON input file of a batch (DESIGN.md §3). `knots(s)` names spline `s`'s spacing
/// (`"uniform"`, `"chordal"`, `"centripetal"`) or `None` for an explicit array.
pub fn input_json(batch: &Batch, knots: impl Fn(usize) -> Option<&'static str>) -> String {
    use serde_json::{Value, json};
    let dim = batch.dim();
    let rows = |flat: &[f64]| -> Value { flat.chunks(dim).map(|r| r.to_vec()).collect() };
    let splines: Vec<Value> = (0..batch.len())
        .map(|s| {
            let mut o = serde_json::Map::new();
            o.insert("points".into(), rows(batch.points(s)));
            match batch.end(s) {
                End::Tangents(t) => {
                    o.insert("tangents".into(), rows(t));
                }
                End::Clamped { start, end } => {
                    o.insert("end".into(), json!("clamped"));
                    o.insert("start_tangent".into(), json!(start[..dim]));
                    o.insert("end_tangent".into(), json!(end[..dim]));
                }
                end => {
                    o.insert("end".into(), json!(end.name()));
                }
            }
            o.insert(
                "knots".into(),
                match knots(s) {
                    Some(name) => json!(name),
                    None => json!(batch.knots(s)),
                },
            );
            Value::Object(o)
        })
        .collect();
    serde_json::to_string(&json!({ "splines": splines })).expect("serialisable")
}

/// The knot spacing `random::mixed` gives spline `s`: `(s / 6) % 4`.
pub fn mixed_knots(s: usize) -> Option<&'static str> {
    ["uniform", "chordal", "centripetal"]
        .get((s / 6) % 4)
        .copied()
}

/// Writes `batch` as a JSON input file at `path` and returns the curves the binary will
/// see: the file read back and solved. The values read back must be within a few ulps of
/// the batch's (the JSON parser is not guaranteed to round-trip every f64 exactly).
pub fn write_input(
    path: &Path,
    batch: &Batch,
    knots: impl Fn(usize) -> Option<&'static str>,
) -> Curves {
    std::fs::write(path, input_json(batch, knots)).expect("write input");
    let back = hermite::io::read_input(path.to_str().unwrap(), &Default::default())
        .expect("the input file reads back");
    assert_eq!(back.len(), batch.len(), "{}: spline count", path.display());
    assert_eq!(
        back.node_offsets(),
        batch.node_offsets(),
        "{}",
        path.display()
    );
    let close = |a: &[f64], b: &[f64]| {
        a.len() == b.len()
            && a.iter()
                .zip(b)
                .all(|(x, y)| (x - y).abs() <= 1e-14 * x.abs().max(y.abs()))
    };
    for s in 0..batch.len() {
        assert_eq!(back.end(s).name(), batch.end(s).name(), "spline {s}: end");
        assert!(
            close(back.points(s), batch.points(s)),
            "spline {s}: points differ"
        );
        assert!(
            close(back.knots(s), batch.knots(s)),
            "spline {s}: knots differ"
        );
        if let (End::Tangents(a), End::Tangents(b)) = (back.end(s), batch.end(s)) {
            assert!(close(a, b), "spline {s}: tangents differ");
        }
    }
    hermite::solve(back)
}

/// Runs the `hermite` binary with `args` and extra environment variables.
pub fn hermite(args: &[&str], envs: &[(&str, &str)]) -> Output {
    let mut command = Command::new(env!("CARGO_BIN_EXE_hermite"));
    command.args(args);
    for (k, v) in envs {
        command.env(k, v);
    }
    command.output().expect("the hermite binary runs")
}

/// Asserts a successful run, showing its standard error otherwise.
pub fn assert_success(out: &Output, what: &str) {
    assert!(
        out.status.success(),
        "{what}: {} ; stderr: {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Per-row metadata of a CSV output: (spline, segment, t as written).
pub type CsvRows = Vec<(usize, usize, String)>;

/// Reads a CSV output (`spline,segment,t,x,...[,dx,...]`) back into samples.
pub fn read_csv(path: &Path, dim: usize, per: u32) -> (CsvRows, Samples) {
    let text = std::fs::read_to_string(path).expect("read csv output");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    let axes = &["x", "y", "z", "w"][..dim];
    assert_eq!(&header[..3], ["spline", "segment", "t"], "csv header");
    assert_eq!(&header[3..3 + dim], axes, "csv header");
    let orders = (header.len() - 3) / dim - 1;
    assert_eq!(
        header.len(),
        3 + dim * (1 + orders),
        "csv header: {header:?}"
    );
    for (order, prefix) in ["d", "dd"].iter().enumerate().take(orders) {
        let d: Vec<String> = axes.iter().map(|a| format!("{prefix}{a}")).collect();
        let at = 3 + dim * (1 + order);
        assert_eq!(header[at..at + dim], d, "csv header");
    }
    let (mut rows, mut points) = (Vec::new(), Vec::new());
    let mut derivs: [Vec<f32>; 2] = Default::default();
    let mut offsets = Vec::new();
    for (n, line) in lines.enumerate() {
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f.len(), header.len(), "csv row {n}: {line}");
        let spline: usize = f[0].parse().unwrap();
        if spline == offsets.len() {
            offsets.push(n);
        }
        assert_eq!(
            spline + 1,
            offsets.len(),
            "csv row {n}: splines out of order"
        );
        rows.push((spline, f[1].parse().unwrap(), f[2].to_owned()));
        points.extend(f[3..3 + dim].iter().map(|v| v.parse::<f32>().unwrap()));
        for (order, d) in derivs.iter_mut().enumerate().take(orders) {
            let at = 3 + dim * (1 + order);
            d.extend(f[at..at + dim].iter().map(|v| v.parse::<f32>().unwrap()));
        }
    }
    offsets.push(rows.len());
    let [d1, d2] = derivs;
    let derivs = [(orders >= 1).then_some(d1), (orders >= 2).then_some(d2)];
    let samples = samples(per, dim, offsets, points, derivs);
    (rows, samples)
}

/// Parses a JSON output of the command with a strict parser (serde_json reads no `inf`,
/// `NaN` or trailing commas): every test that writes JSON reads it through here.
pub fn parse_json_output(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{} is not JSON: {e}", path.display()))
}

/// Reads a JSON output back: the `t` of every spline, and the samples.
pub fn read_json(path: &Path, dim: usize, per: u32) -> (Vec<Vec<f64>>, Samples) {
    let v = parse_json_output(path);
    let splines = v["splines"].as_array().expect("splines");
    let (mut offsets, mut points) = (vec![0], Vec::new());
    let mut ts = Vec::new();
    let mut derivs: [Vec<f32>; 2] = Default::default();
    let flat = |rows: &serde_json::Value, out: &mut Vec<f32>| {
        for r in rows.as_array().expect("rows") {
            let r = r.as_array().expect("a row");
            assert_eq!(r.len(), dim, "json row {r:?}");
            out.extend(r.iter().map(|v| v.as_f64().unwrap() as f32));
        }
    };
    for s in splines {
        let t: Vec<f64> = s["t"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let before = *offsets.last().unwrap();
        flat(&s["points"], &mut points);
        assert_eq!(points.len(), (before + t.len()) * dim);
        for (d, key) in derivs.iter_mut().zip(["derivatives", "second_derivatives"]) {
            if !s[key].is_null() {
                flat(&s[key], d);
                assert_eq!(d.len(), points.len());
            }
        }
        offsets.push(before + t.len());
        ts.push(t);
    }
    let derivs = derivs.map(|d| (!d.is_empty()).then_some(d));
    (ts, samples(per, dim, offsets, points, derivs))
}

/// Reads an `.npy` file: (descr, shape, data bytes).
pub fn read_npy(path: &Path) -> (String, Vec<usize>, Vec<u8>) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(&bytes[..8], b"\x93NUMPY\x01\x00", "npy magic");
    let len = usize::from(u16::from_le_bytes([bytes[8], bytes[9]]));
    assert_eq!((10 + len) % 64, 0, "npy header alignment");
    let header = std::str::from_utf8(&bytes[10..10 + len]).expect("ascii header");
    assert!(header.ends_with('\n'), "npy header ends with a newline");
    let field = |key: &str| {
        let at = header
            .find(key)
            .unwrap_or_else(|| panic!("{key} in {header}"))
            + key.len();
        header[at..].trim_start_matches([':', ' ', '\'']).to_owned()
    };
    let descr = field("'descr'");
    let descr = descr[..descr.find('\'').unwrap()].to_owned();
    assert!(field("'fortran_order'").starts_with("False"));
    let shape = field("'shape'");
    let shape: Vec<usize> = shape[1..shape.find(')').unwrap()]
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.parse().unwrap())
        .collect();
    (descr, shape, bytes[10 + len..].to_vec())
}

/// Reads an NPY output (`OUT.npy`, `OUT.offsets.npy`, `OUT.derivatives.npy` if present)
/// back into samples.
pub fn read_npy_samples(path: &Path, dim: usize, per: u32) -> Samples {
    let f32s = |data: &[u8]| -> Vec<f32> {
        data.chunks_exact(4)
            .map(|b| f32::from_le_bytes(b.try_into().unwrap()))
            .collect()
    };
    let (descr, shape, data) = read_npy(path);
    assert_eq!(descr, "<f4");
    assert_eq!(shape.len(), 2);
    assert_eq!(shape[1], dim);
    assert_eq!(data.len(), shape[0] * dim * 4);
    let stem = path.file_stem().unwrap().to_string_lossy().into_owned();
    let (descr, oshape, odata) = read_npy(&path.with_file_name(format!("{stem}.offsets.npy")));
    assert_eq!(descr, "<u8");
    assert_eq!(oshape.len(), 1);
    let mut offsets: Vec<usize> = odata
        .chunks_exact(8)
        .map(|b| u64::from_le_bytes(b.try_into().unwrap()) as usize)
        .collect();
    assert_eq!(offsets.len(), oshape[0]);
    offsets.push(shape[0]);
    let derivatives = ["derivatives", "second_derivatives"].map(|name| {
        let dpath = path.with_file_name(format!("{stem}.{name}.npy"));
        dpath.exists().then(|| {
            let (descr, dshape, ddata) = read_npy(&dpath);
            assert_eq!(descr, "<f4");
            assert_eq!(dshape, shape);
            f32s(&ddata)
        })
    });
    samples(per, dim, offsets, f32s(&data), derivatives)
}

/// Samples read back from a file, laid out at `per` samples per segment.
fn samples(
    per: u32,
    dim: usize,
    offsets: Vec<usize>,
    points: Vec<f32>,
    [derivatives, second_derivatives]: [Option<Vec<f32>>; 2],
) -> Samples {
    let order = u32::from(derivatives.is_some()) + u32::from(second_derivatives.is_some());
    let layout = hermite::Layout {
        sampling: hermite::Sampling::per_segment(per),
        derivatives: hermite::Derivatives::from_order(order).unwrap(),
        dim,
        offsets,
        placement: None,
    };
    Samples {
        layout,
        points,
        derivatives,
        second_derivatives,
    }
}

/// A fresh directory for one test's files.
pub fn temp_dir() -> tempfile::TempDir {
    tempfile::tempdir().expect("a temporary directory")
}

/// Standard error without the lines that Mesa prints when `XDG_RUNTIME_DIR` is unset.
pub fn stderr_lines(out: &Output) -> Vec<String> {
    String::from_utf8_lossy(&out.stderr)
        .lines()
        .filter(|l| !l.contains("XDG_RUNTIME_DIR"))
        .map(str::to_owned)
        .collect()
}

/// Batches that sampling by tolerance must get right, with the tolerances to try on each:
/// every end condition x knot spacing in dims 1 to 4 at magnitude 1; near-straight and
/// cusp-like splines; tiny (1e-6) and huge (1e6) ones.
pub fn tolerance_cases() -> Vec<(String, Batch, Vec<f64>)> {
    // (what, batch, tolerances): every end condition x knot spacing, at magnitude 1.
    let mut rng = random::Rng::new(77);
    let mut cases: Vec<(String, Batch, Vec<f64>)> = (1..=4)
        .map(|dim| {
            let batch = random::mixed_unit(dim, 96, 30 + dim as u64);
            (
                format!("every end and spacing, dim {dim}"),
                batch,
                vec![1e-1, 1e-3, 1e-5],
            )
        })
        .collect();
    let mut special = Batch::new(2).unwrap();
    for _ in 0..40 {
        // Near-straight: points on a line, nudged by 1e-9 of its length.
        let p: Vec<f64> = (0..8)
            .flat_map(|i| {
                let x = f64::from(i);
                [x, 0.5 * x + 1e-9 * rng.uniform(-1.0, 1.0)]
            })
            .collect();
        special.push(&p, End::Natural, &Knots::Chordal).unwrap();
        // Cusp-like: explicit tangents reversing at a point, and zero tangents.
        let t = [1.0, 0.0, -1.0, 0.0, 0.0, 0.0];
        special
            .push(
                &[0.0, 0.0, 1.0, 0.0, 1.0, 1.0],
                End::Tangents(t.to_vec()),
                &Knots::Uniform,
            )
            .unwrap();
    }
    cases.push((
        "near-straight and cusp-like".into(),
        special,
        vec![1e-2, 1e-4, 1e-6],
    ));
    // Hard single segments from their Bézier control points (tangents 3 (b1 - b0) and
    // 3 (b3 - b2)): a loop, a true cusp (c' vanishes inside the segment), an S with its
    // inflection.
    let mut hard = Batch::new(2).unwrap();
    let beziers = [
        [[0.0, 0.0], [2.0, 2.0], [-1.0, 2.0], [1.0, 0.0]],
        [[0.0, 0.0], [1.0, 1.0], [0.0, 1.0], [1.0, 0.0]],
        [[0.0, 0.0], [1.0, 1.0], [0.0, -1.0], [1.0, 0.0]],
    ];
    for b in beziers {
        let t = [
            3.0 * (b[1][0] - b[0][0]),
            3.0 * (b[1][1] - b[0][1]),
            3.0 * (b[3][0] - b[2][0]),
            3.0 * (b[3][1] - b[2][1]),
        ];
        let p = [b[0][0], b[0][1], b[3][0], b[3][1]];
        hard.push(&p, End::Tangents(t.to_vec()), &Knots::Uniform)
            .unwrap();
    }
    cases.push((
        "loop, cusp, inflection".into(),
        hard,
        vec![1e-1, 1e-3, 1e-5],
    ));
    // Long near-straight splines: 1e6 long, nudged by 1 (tolerances over f32's resolution
    // there, 1e6 · 2^-24, so that the device can decide as the host does).
    let mut long = Batch::new(2).unwrap();
    for _ in 0..20 {
        let p: Vec<f64> = (0..6)
            .flat_map(|i| {
                let x = 2e5 * f64::from(i);
                [x, -0.25 * x + rng.uniform(-1.0, 1.0)]
            })
            .collect();
        long.push(&p, End::NotAKnot, &Knots::Chordal).unwrap();
    }
    cases.push(("long near-straight".into(), long, vec![10.0, 1.0]));
    // 1e25: squares of the bounds and of T past f32's range (the device places in units of
    // T where T is over 1).
    for scale in [1e-6, 1e6, 1e25] {
        let mut batch = Batch::new(2).unwrap();
        for _ in 0..40 {
            let p: Vec<f64> = (0..6)
                .flat_map(|_| {
                    [
                        rng.uniform(-1.0, 1.0) * scale,
                        rng.uniform(-1.0, 1.0) * scale,
                    ]
                })
                .collect();
            batch.push(&p, End::NotAKnot, &Knots::Centripetal).unwrap();
        }
        let ts = [1e-1, 1e-3, 1e-5].map(|t| t * scale).to_vec();
        cases.push((format!("magnitude {scale:e}"), batch, ts));
    }
    cases
}
