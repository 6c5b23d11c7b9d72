//! The page's side in wasm (`web/index.html` and `web/page.js` call it): a batch generated
//! (the benchmark's, or every end condition and knot spacing, seeded) or parsed from a
//! dropped JSON or CSV file by the library's own parser; its slopes solved in f64;
//! evaluated on WebGPU through hermite's async face into buffers that stay on the device;
//! drawn from there onto the canvas by `hermite render`'s triangle pass; read back and
//! checked against the f64 reference as `hermite check` does. Without WebGPU the CPU twin
//! evaluates in wasm, the same check runs, and the page draws the exact Béziers on a 2-D
//! canvas.

use std::cell::RefCell;
use std::rc::Rc;

use hermite::check::{self, F32_TOLERANCE};
use hermite::gpu::render::{self, Draw, FORMAT, Method, Renderer, RendererOptions, Spans, Style};
use hermite::gpu::{Gpu, GpuOptions, Resident};
use hermite::io::{self, Defaults};
use hermite::testing::random;
use hermite::{Batch, Curves, Derivatives, End, Knots, Samples, Sampling};
use serde_json::{Value, json};
use wasm_bindgen::prelude::*;
use web_time::Instant;

/// The WebGPU side: the device, the canvas's surface, the triangle renderer.
struct Device {
    gpu: Rc<Gpu>,
    surface: wgpu::Surface<'static>,
    renderer: Renderer,
}

/// One batch on the page: its input (kept to move it frame after frame), its curves, and
/// what the device holds for them.
struct Loaded {
    batch: Batch,
    /// Each spline's knots, as the batch computed them (kept while its points move).
    knots: Vec<Knots>,
    curves: Curves,
    sampling: Sampling,
    resident: Option<Resident>,
    spans: Option<Spans>,
    samples: Option<Samples>,
}

struct State {
    size: [u32; 2],
    /// WebGPU, or why there is none.
    device: Result<Device, String>,
    loaded: Option<Loaded>,
}

/// The page's state, shared with the futures its async calls return.
#[wasm_bindgen]
pub struct Page(Rc<RefCell<State>>);

fn error(e: impl std::fmt::Display) -> JsValue {
    JsError::new(&e.to_string()).into()
}

fn seconds(t: Instant) -> f64 {
    t.elapsed().as_secs_f64()
}

/// Opens WebGPU's adapter and device through the library's async face and configures the
/// canvas for the renderer's format.
async fn open_device(canvas: web_sys::HtmlCanvasElement) -> Result<Device, String> {
    if !wgpu::util::is_browser_webgpu_supported().await {
        return Err("this browser offers no WebGPU adapter".into());
    }
    let gpu = Gpu::open(&GpuOptions::DEFAULT)
        .await
        .map_err(|e| e.to_string())?;
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
    desc.backends = wgpu::Backends::BROWSER_WEBGPU;
    let (width, height) = (canvas.width(), canvas.height());
    let surface = wgpu::Instance::new(desc)
        .create_surface(wgpu::SurfaceTarget::Canvas(canvas))
        .map_err(|e| format!("the canvas: {e}"))?;
    surface.configure(
        gpu.device(),
        &wgpu::SurfaceConfiguration {
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            format: FORMAT,
            width,
            height,
            present_mode: wgpu::PresentMode::Fifo,
            desired_maximum_frame_latency: 2,
            alpha_mode: wgpu::CompositeAlphaMode::Opaque,
            color_space: wgpu::SurfaceColorSpace::Auto,
            view_formats: vec![],
        },
    );
    // Tiles size their lists by a readback inside the draw, which a browser cannot wait
    // for: the page draws by triangles.
    let options = RendererOptions::DEFAULT.with_method(Method::Triangles);
    let renderer = Renderer::new(gpu.device(), FORMAT, &options).map_err(|e| e.to_string())?;
    gpu.done().await.map_err(|e| e.to_string())?;
    Ok(Device {
        gpu: Rc::new(gpu),
        surface,
        renderer,
    })
}

/// The adapter as `hermite info --json` names it, with the limits that bound a chunk.
fn adapter_json(gpu: &Gpu) -> Value {
    let (i, l) = (gpu.info(), gpu.limits());
    json!({
        "name": i.name, "vendor": i.vendor, "device": i.device, "device_type": format!("{:?}", i.device_type),
        "driver": i.driver, "driver_info": i.driver_info, "backend": format!("{:?}", i.backend),
        "max_buffer_size": l.max_buffer_size,
        "max_storage_buffer_binding_size": l.max_storage_buffer_binding_size,
        "max_compute_workgroups_per_dimension": l.max_compute_workgroups_per_dimension,
        "max_texture_dimension_2d": l.max_texture_dimension_2d,
        "timestamp_query": gpu.features().contains(wgpu::Features::TIMESTAMP_QUERY),
        "kernel_shape": format!("{:?}", gpu.shape()).to_lowercase(),
    })
}

/// `batch` with every point moved along a slow circle of `amplitude` (of each spline's
/// size), phase `t`: the animated benchmark's next input, the same splines, end conditions
/// and knots.
fn moved(batch: &Batch, knots: &[Knots], t: f64, amplitude: f64) -> hermite::Result<Batch> {
    let dim = batch.dim();
    let mut next = Batch::new(dim)?;
    next.reserve(batch.len(), batch.total_points());
    let mut p = Vec::new();
    for (s, knots) in knots.iter().enumerate() {
        let points = batch.points(s);
        let (lo, hi) = points
            .iter()
            .fold((f64::MAX, f64::MIN), |(lo, hi), &v| (lo.min(v), hi.max(v)));
        let a = amplitude * (hi - lo).max(f64::MIN_POSITIVE);
        p.clear();
        p.extend(points.iter().enumerate().map(|(i, v)| {
            let phase = t + (i / dim) as f64 * 0.7 + s as f64 * 0.13;
            v + a * if i % dim == 0 {
                phase.cos()
            } else {
                phase.sin()
            }
        }));
        next.push(&p, batch.end(s).clone(), knots)?;
    }
    Ok(next)
}

impl State {
    fn load(&mut self, batch: Batch, samples_per_segment: u32) -> Result<(), JsValue> {
        let sampling = Sampling::per_segment(samples_per_segment);
        sampling.validate().map_err(error)?;
        let knots = (0..batch.len())
            .map(|s| Knots::Explicit(batch.knots(s).to_vec()))
            .collect();
        let curves = hermite::solve(batch.clone());
        self.loaded = Some(Loaded {
            batch,
            knots,
            curves,
            sampling,
            resident: None,
            spans: None,
            samples: None,
        });
        Ok(())
    }

    /// Draws the loaded batch's resident samples onto the canvas and presents them.
    fn draw(&self) -> Result<(), JsValue> {
        let (Ok(d), Some(l)) = (&self.device, &self.loaded) else {
            return Ok(());
        };
        let (Some(resident), Some(spans)) = (&l.resident, &l.spans) else {
            return Ok(());
        };
        let frame = match d.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(f)
            | wgpu::CurrentSurfaceTexture::Suboptimal(f) => f,
            _ => return Err(error("the canvas gave no texture to draw into")),
        };
        let target = frame.texture.create_view(&Default::default());
        let view = render::view_of(&l.curves, self.size);
        let gpu = &d.gpu;
        let mut encoder = gpu.device().create_command_encoder(&Default::default());
        d.renderer
            .draw(
                &mut encoder,
                &Draw {
                    device: gpu.device(),
                    queue: gpu.queue(),
                    target: &target,
                    clear: Some(wgpu::Color::WHITE),
                    points: &resident.points,
                    spans,
                    view: &view,
                    style: &Style::DEFAULT,
                },
            )
            .map_err(error)?;
        gpu.queue().submit([encoder.finish()]);
        gpu.queue().present(frame);
        Ok(())
    }
}

#[wasm_bindgen]
impl Page {
    /// The page on `canvas`: WebGPU where `webgpu` and the browser allow it, else the CPU.
    pub async fn open(canvas: web_sys::HtmlCanvasElement, webgpu: bool) -> Page {
        let size = [canvas.width(), canvas.height()];
        let device = if webgpu {
            open_device(canvas).await
        } else {
            Err("WebGPU turned off".into())
        };
        Page(Rc::new(RefCell::new(State {
            size,
            device,
            loaded: None,
        })))
    }

    /// The adapter (JSON), or `null` without WebGPU.
    pub fn adapter(&self) -> String {
        match &self.0.borrow().device {
            Ok(d) => adapter_json(&d.gpu).to_string(),
            Err(_) => "null".into(),
        }
    }

    /// Why there is no WebGPU, or `undefined` where there is.
    pub fn no_webgpu(&self) -> Option<String> {
        self.0.borrow().device.as_ref().err().cloned()
    }

    /// Generates a batch: `bench` (the benchmark's: natural splines of `points` random
    /// points, uniform knots) or `mixed` (every end condition × knot spacing, 2 to 64
    /// points, magnitudes 1e-3 to 1e4), seeded, and solves it.
    pub fn generate(
        &self,
        kind: &str,
        dim: usize,
        splines: usize,
        points: usize,
        seed: u64,
        samples_per_segment: u32,
    ) -> Result<(), JsValue> {
        if !(1..=4).contains(&dim) {
            return Err(error(format!("dim {dim}: expected 1 to 4")));
        }
        let batch = match kind {
            "bench" if points >= 2 => random::uniform(dim, splines, points, seed),
            "bench" => return Err(error(format!("{points} points: expected at least 2"))),
            "mixed" => random::mixed(dim, splines, seed),
            other => return Err(error(format!("batch {other:?}: expected bench or mixed"))),
        };
        self.0.borrow_mut().load(batch, samples_per_segment)
    }

    /// Parses a dropped file by the command's rules (JSON or CSV, by its name's extension,
    /// else by its first character; `natural` and `uniform` where it does not say) and
    /// solves it; its one-line error otherwise.
    pub fn parse(&self, name: &str, text: &str, samples_per_segment: u32) -> Result<(), JsValue> {
        let json = match name.rsplit_once('.').map(|(_, e)| e.to_ascii_lowercase()) {
            Some(e) if e == "json" => Some(true),
            Some(e) if e == "csv" => Some(false),
            Some(e) if e == "npy" => {
                return Err(error(format!(
                    "{name}: NPY input needs its .offsets.npy sibling: drop JSON or CSV here"
                )));
            }
            _ => None,
        };
        let defaults = Defaults {
            end: End::Natural,
            knots: Knots::Uniform,
        };
        let batch = io::parse_input(name, text, json, &defaults).map_err(error)?;
        self.0.borrow_mut().load(batch, samples_per_segment)
    }

    /// Solves, evaluates, draws, reads back and checks the loaded batch, timing each
    /// step; resolves to a JSON report.
    pub fn run(&self) -> js_sys::Promise {
        let state = Rc::clone(&self.0);
        wasm_bindgen_futures::future_to_promise(async move {
            run(&state).await.map(|v| JsValue::from_str(&v.to_string()))
        })
    }

    /// One frame of the animated benchmark at phase `t`: the points moved, solved again,
    /// evaluated into the same device buffers, drawn; resolves to the frame's timings
    /// (JSON) once the device has finished it.
    pub fn frame(&self, t: f64) -> js_sys::Promise {
        let state = Rc::clone(&self.0);
        wasm_bindgen_futures::future_to_promise(async move {
            frame(&state, t)
                .await
                .map(|v| JsValue::from_str(&v.to_string()))
        })
    }

    /// The last samples read back (positions), as an `.npy` file's bytes: float32 of shape
    /// (samples, dim), as `hermite eval -o OUT.npy` writes.
    pub fn samples_npy(&self) -> Result<Vec<u8>, JsValue> {
        let state = self.0.borrow();
        let samples = state
            .loaded
            .as_ref()
            .and_then(|l| l.samples.as_ref())
            .ok_or_else(|| error("no samples yet"))?;
        let mut out = Vec::new();
        io::npy::write_f32(&mut out, &samples.points, samples.layout.dim).map_err(error)?;
        Ok(out)
    }

    /// For the 2-D canvas: every segment's Bézier in pixels (x0, y0, x1, y1, x2, y2, x3,
    /// y3; 1-D splines as the graph (t, x)), in the view `hermite render` fits.
    pub fn beziers(&self) -> Vec<f64> {
        let state = self.0.borrow();
        let Some(l) = &state.loaded else {
            return Vec::new();
        };
        let view = render::view_of(&l.curves, state.size);
        let mut out = Vec::with_capacity(l.curves.total_segments() * 8);
        for s in 0..l.curves.len() {
            for k in 0..l.curves.segments(s) {
                for p in l.curves.bezier_xy(s, k) {
                    out.extend(view.to_pixel(p));
                }
            }
        }
        out
    }

    /// Each spline's segment count and colour (`rgb(r, g, b)`), for the 2-D canvas.
    pub fn strokes(&self) -> String {
        let state = self.0.borrow();
        let Some(l) = &state.loaded else {
            return "[]".into();
        };
        let palette = Style::DEFAULT.palette();
        let v: Vec<Value> = (0..l.curves.len())
            .map(|s| {
                let c = palette.colour(s).map(|c| (c * 255.0).round() as u8);
                json!([
                    l.curves.segments(s),
                    format!("rgb({},{},{})", c[0], c[1], c[2])
                ])
            })
            .collect();
        json!({"width": Style::DEFAULT.line_width(), "strokes": v}).to_string()
    }
}

/// What the batch is, with `hermite bench --json`'s keys.
fn batch_json(l: &Loaded) -> Value {
    let layout_len = l.samples.as_ref().map_or(0, |s| s.layout.len());
    json!({
        "hermite_version": env!("CARGO_PKG_VERSION"),
        "splines": l.curves.len(),
        "points": l.batch.total_points(),
        "dim": l.curves.dim(),
        "samples_per_segment": match l.sampling { Sampling::PerSegment(s) => s, _ => 0 },
        "samples": layout_len,
        "output_bytes": layout_len * l.curves.dim() * 4,
    })
}

async fn run(state: &Rc<RefCell<State>>) -> Result<Value, JsValue> {
    let start = Instant::now();
    // Solve again, timed (the load solved it once to validate).
    let (solve_s, knots) = {
        let mut s = state.borrow_mut();
        let l = s.loaded.as_mut().ok_or_else(|| error("no batch loaded"))?;
        let t = Instant::now();
        l.curves = hermite::solve(l.batch.clone());
        (seconds(t), l.batch.total_points())
    };
    let gpu_side = state.borrow().device.is_ok();
    let mut report = json!({});
    if gpu_side {
        // Evaluate into resident buffers: packing and submitting, then the device's work.
        let t = Instant::now();
        {
            let mut s = state.borrow_mut();
            let State { device, loaded, .. } = &mut *s;
            let (d, l) = (
                device.as_ref().map_err(error)?,
                loaded.as_mut().expect("loaded"),
            );
            l.resident = None;
            let resident = d
                .gpu
                .evaluate_resident(&l.curves, &l.sampling, Derivatives::None)
                .map_err(error)?;
            l.spans = Some(Spans::new(d.gpu.device(), &l.curves, &resident.layout).map_err(error)?);
            l.resident = Some(resident);
        }
        let upload_s = seconds(t);
        done(state).await?;
        let evaluate_s = seconds(t);
        let t = Instant::now();
        state.borrow().draw()?;
        done(state).await?;
        let draw_s = seconds(t);
        let t = Instant::now();
        // No borrow of the state is held across an await: the handles are taken out.
        let (gpu, resident) = {
            let mut s = state.borrow_mut();
            let gpu = Rc::clone(&s.device.as_ref().map_err(error)?.gpu);
            (gpu, s.loaded.as_mut().expect("loaded").resident.take())
        };
        let resident = resident.ok_or_else(|| error("no resident samples"))?;
        let samples = resident.read(&gpu).await.map_err(error);
        state.borrow_mut().loaded.as_mut().expect("loaded").resident = Some(resident);
        let samples = samples?;
        let readback_s = seconds(t);
        report = json!({
            "backend": "gpu",
            "adapter": adapter_json(&state.borrow().device.as_ref().map_err(error)?.gpu),
            "upload_s": upload_s,
            "kernel_wall_s": evaluate_s - upload_s,
            "evaluate_s": evaluate_s,
            "draw_s": draw_s,
            "readback_s": readback_s,
        });
        state.borrow_mut().loaded.as_mut().expect("loaded").samples = Some(samples);
    } else {
        let t = Instant::now();
        let mut s = state.borrow_mut();
        let l = s.loaded.as_mut().expect("loaded");
        let samples =
            hermite::cpu::evaluate(&l.curves, &l.sampling, Derivatives::None).map_err(error)?;
        l.samples = Some(samples);
        report["backend"] = "cpu".into();
        report["evaluate_s"] = seconds(t).into();
    }
    let t = Instant::now();
    let comparison = {
        let s = state.borrow();
        let l = s.loaded.as_ref().expect("loaded");
        check::compare(&l.curves, l.samples.as_ref().expect("samples")).map_err(error)?
    };
    let verify_s = seconds(t);
    let end_to_end_s = seconds(start);
    let s = state.borrow();
    let l = s.loaded.as_ref().expect("loaded");
    let samples = l.samples.as_ref().map_or(0, |s| s.layout.len());
    let mut out = batch_json(l);
    for (k, v) in report.as_object().expect("an object") {
        out[k] = v.clone();
    }
    out["solve_s"] = solve_s.into();
    out["solve_knots_per_s"] = (knots as f64 / solve_s).into();
    out["verify_s"] = verify_s.into();
    out["end_to_end_s"] = end_to_end_s.into();
    out["end_to_end_samples_per_s"] = (samples as f64 / end_to_end_s).into();
    if let Some(e) = out.get("evaluate_s").and_then(Value::as_f64) {
        out["evaluate_samples_per_s"] = (samples as f64 / e).into();
    }
    out["compared"] = comparison.samples.into();
    out["max_rel"] = comparison.max_rel.into();
    out["failures"] = comparison.failures.into();
    out["tolerance"] = F32_TOLERANCE.into();
    out["passed"] = comparison.passed().into();
    Ok(out)
}

/// Awaits the device's work submitted so far, holding no borrow of the state meanwhile.
async fn done(state: &Rc<RefCell<State>>) -> Result<(), JsValue> {
    let gpu = {
        let s = state.borrow();
        match &s.device {
            Ok(d) => Rc::clone(&d.gpu),
            Err(_) => return Ok(()),
        }
    };
    gpu.done().await.map_err(error)
}

async fn frame(state: &Rc<RefCell<State>>, t: f64) -> Result<Value, JsValue> {
    let start = Instant::now();
    let (solve_s, evaluate_s, draw_s) = {
        let mut s = state.borrow_mut();
        let State { device, loaded, .. } = &mut *s;
        let l = loaded.as_mut().ok_or_else(|| error("no batch loaded"))?;
        let tt = Instant::now();
        let batch = moved(&l.batch, &l.knots, t, 0.02).map_err(error)?;
        l.curves = hermite::solve(batch);
        let solve_s = seconds(tt);
        let tt = Instant::now();
        match (device.as_ref(), &l.resident) {
            (Ok(d), Some(r)) => d.gpu.evaluate_resident_into(&l.curves, r).map_err(error)?,
            (Ok(_), None) => return Err(error("run the batch once before animating it")),
            (Err(_), _) => {
                l.samples = Some(
                    hermite::cpu::evaluate(&l.curves, &l.sampling, Derivatives::None)
                        .map_err(error)?,
                );
            }
        }
        let evaluate_s = seconds(tt);
        (solve_s, evaluate_s, Instant::now())
    };
    state.borrow().draw()?;
    done(state).await?;
    Ok(json!({
        "solve_s": solve_s,
        "evaluate_submit_s": evaluate_s,
        "draw_and_device_s": seconds(draw_s),
        "frame_s": seconds(start),
    }))
}
