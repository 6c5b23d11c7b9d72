//! `hermite bench --render`.

use std::process::ExitCode;
use std::time::{Duration, Instant};

use hermite::{Derivatives, Error, Layout, Result, Sampling};

use crate::cli::random;
use hermite::testing::report::{Adapter, Host, VERSION};

use super::measure::{Ratio, gpu, interleaved, middle, store_loop};
use super::options::Options;

/// `hermite bench --render`: per frame, interleaved run by run, (0) `hermite render`'s
/// path end to end (solve, samples within a quarter pixel, evaluated on the device, drawn,
/// read back), (1) a frame from device-resident samples (evaluate per segment into a
/// [`hermite::gpu::Resident`], draw, read back), (2) the path a renderer takes without this
/// crate (evaluate on the CPU, upload a vertex buffer, draw, read back), (3) tiny-skia
/// stroking the exact Béziers on the CPU with rayon (one pixmap per thread, composited),
/// (7) the CPU renderer end to end (solve, samples within a quarter pixel evaluated on the
/// CPU, drawn by the tile rasteriser's twin on all cores).
pub(super) fn render(o: &Options) -> Result<ExitCode> {
    use hermite::gpu::render::{
        self as draw, Canvas, FORMAT, Method, Picture, Renderer, RendererOptions, Style,
    };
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
    let renderer = Renderer::new(gpu.device(), FORMAT, &RendererOptions::DEFAULT)?;
    let canvas = Canvas::new(&gpu, &curves, &layout, o.size)?;
    // The rasteriser `Method::Auto` picks for the frames, and the other one, timed on the
    // resident frame as well.
    let cover = canvas.spans.cover(&view, &style);
    let (chosen, other) = if cover >= draw::DENSE {
        (Method::Tiles, Method::Triangles)
    } else {
        (Method::Triangles, Method::Tiles)
    };
    let other_renderer = Renderer::new(
        gpu.device(),
        FORMAT,
        &RendererOptions::DEFAULT.with_method(other),
    )?;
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
    let mut ink = [0u64; 6];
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
                let pixmap = crate::cli::skia::draw(&curves, &view, &style, threads);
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
            6 => {
                gpu.evaluate_resident_into(&curves, &held)?;
                let image = canvas.draw(&gpu, &other_renderer, &held.points, &view, &style)?;
                count(4, &image.rgba);
            }
            _ => {
                let c = hermite::solve(batch.clone());
                let image = hermite::render::cpu::render(&c, &picture)?;
                count(5, &image.rgba);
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
        cpu_render,
    ] = &times;
    let ratio = |a: &[Duration], b: &[Duration]| Ratio::of(a, b);
    let (skia_vs_cpu, command_vs_cpu) = (ratio(skia, cpu_render), ratio(cpu_render, command));
    let (vs_upload, vs_skia, command_vs_skia, samples_vs_upload) = (
        ratio(uploaded, resident),
        ratio(skia, resident),
        ratio(skia, command),
        ratio(uploaded_samples, resident_samples),
    );
    let ms = |t: &[Duration]| middle(t).as_secs_f64();
    let mut f = serde_json::json!({
        "render": true, "hermite_version": VERSION, "host": Host::here(),
        "device": gpu.describe(), "adapter": Adapter::of(gpu.info()),
        "splines": o.splines, "points": o.points, "dim": o.dim,
        "samples_per_segment": o.samples, "samples": layout.len(),
        "render_samples": placed.len(),
        "width": o.size[0], "height": o.size[1], "line_width": style.line_width(),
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
    // The CPU renderer's row (a second object: one macro call this long passes its
    // recursion limit).
    let cpu = serde_json::json!({
        "cpu_render_end_to_end_s": ms(cpu_render), "cpu_threads": threads,
        "tiny_skia_over_cpu_render": skia_vs_cpu.median,
        "tiny_skia_over_cpu_render_spread": skia_vs_cpu.spread,
        "cpu_render_over_render_end_to_end": command_vs_cpu.median,
        "cpu_render_over_render_end_to_end_spread": command_vs_cpu.spread,
    });
    if let (Some(f), serde_json::Value::Object(cpu)) = (f.as_object_mut(), cpu) {
        f.extend(cpu);
    }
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
        style.line_width(),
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
    println!(
        "CPU renderer, {threads} threads     {:9.1} ms  {:5.2}x hermite render end to end (±{:.0} %); tiny-skia takes {:.1}x its time (±{:.0} %)",
        ms(cpu_render) * 1e3,
        command_vs_cpu.median,
        100.0 * command_vs_cpu.spread,
        skia_vs_cpu.median,
        100.0 * skia_vs_cpu.spread
    );
    Ok(ExitCode::SUCCESS)
}
