//! A wgpu application drawing splines with hermite, no command line: evaluate into
//! device-resident buffers, draw them into a texture of its own, read it back, write a PNG.
//!
//! `cargo run --release --example render [OUT.png]` (default `render-example.png`).

use hermite::gpu::Gpu;
use hermite::gpu::render::{Draw, Renderer, RendererOptions, Spans, Style, View, sampling_for};
use hermite::{Batch, Derivatives, End, Error, Knots};

fn main() -> Result<(), Error> {
    let out = std::env::args()
        .nth(1)
        .unwrap_or("render-example.png".into());
    let mut batch = Batch::new(2)?;
    batch.push(
        &[0.0, 0.0, 1.0, 2.0, 3.0, 3.0, 6.0, 3.0, 8.0, 0.0],
        End::Natural,
        &Knots::Uniform,
    )?;
    batch.push(
        &[2.0, 0.4, 3.0, 1.4, 4.5, 0.6],
        End::Periodic,
        &Knots::Chordal,
    )?;
    let curves = hermite::solve(batch);
    let gpu = match Gpu::new() {
        Ok(gpu) => gpu,
        Err(Error::NoAdapter(why)) => {
            eprintln!("no GPU adapter{why}: nothing drawn");
            return Ok(());
        }
        Err(e) => return Err(e),
    };
    let (device, queue) = (gpu.device(), gpu.queue());

    // The batch's exact box fitted into 640x360 with a 5 % margin; samples within a quarter
    // pixel of the curves, left on the device.
    let [w, h] = [640, 360];
    let (lo, hi) = curves.bounds_xy();
    let view = View::fit(lo, hi, [w, h], 0.05);
    let resident = gpu.evaluate_resident(&curves, &sampling_for(&view), Derivatives::None)?;

    // The application's own texture; the renderer draws into any view of its format.
    let format = wgpu::TextureFormat::Rgba8Unorm;
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("my picture"),
        size: wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    });
    let renderer = Renderer::new(device, format, &RendererOptions::DEFAULT)?;
    let spans = Spans::new(device, &curves, &resident.layout)?;
    let mut encoder = device.create_command_encoder(&Default::default());
    let target = texture.create_view(&Default::default());
    let style = Style::default(); // 1.5 px, a colour per spline
    let draw = Draw {
        device,
        queue,
        target: &target,
        clear: Some(wgpu::Color::WHITE),
        points: &resident.points,
        spans: &spans,
        view: &view,
        style: &style,
    };
    renderer.draw(&mut encoder, &draw)?;

    // Read back once: rows padded to 256 bytes in the copy.
    let row = (w * 4).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT);
    let readback = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("readback"),
        size: u64::from(row * h),
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let layout = wgpu::TexelCopyBufferLayout {
        offset: 0,
        bytes_per_row: Some(row),
        rows_per_image: None,
    };
    let copy = wgpu::TexelCopyBufferInfo {
        buffer: &readback,
        layout,
    };
    encoder.copy_texture_to_buffer(texture.as_image_copy(), copy, texture.size());
    queue.submit([encoder.finish()]);
    readback.map_async(wgpu::MapMode::Read, .., |r| r.expect("the picture maps"));
    device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| Error::gpu_from("waiting for the picture", e))?;
    let mapped = readback
        .get_mapped_range(..)
        .map_err(|e| Error::gpu_from("reading back", e))?;
    let rgba: Vec<u8> = mapped
        .chunks(row as usize)
        .flat_map(|r| &r[..w as usize * 4])
        .copied()
        .collect();
    hermite::io::png::write(out.as_ref(), w, h, &rgba)?;
    println!("{} splines drawn into {out}", curves.len());
    Ok(())
}
