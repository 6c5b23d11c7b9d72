//! The texture drawn into and its one readback ([`Target`], [`Image`]).

use crate::error::{Error, Result};
use crate::gpu::Gpu;
use crate::render::Image;

/// The texture format [`render`](super::render()) draws into and [`Target`] makes.
pub const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;

/// A texture to draw into and read back: [`FORMAT`], `RENDER_ATTACHMENT | COPY_SRC`.
#[derive(Debug)]
pub struct Target {
    /// The texture.
    pub texture: wgpu::Texture,
    /// Its view, for [`Renderer::draw`](super::Renderer::draw).
    pub view: wgpu::TextureView,
    /// Width and height in pixels.
    pub size: [u32; 2],
}

impl Target {
    /// A `size` target on `gpu`'s device; a side of 0 or past the device's
    /// `max_texture_dimension_2d` is refused.
    pub fn new(gpu: &Gpu, size: [u32; 2]) -> Result<Self> {
        check_size(size, gpu.limits())?;
        let texture = gpu.device().create_texture(&wgpu::TextureDescriptor {
            label: Some("picture"),
            size: wgpu::Extent3d {
                width: size[0],
                height: size[1],
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let view = texture.create_view(&Default::default());
        Ok(Target {
            texture,
            view,
            size,
        })
    }

    /// Records the copy of the texture into a buffer (rows padded to 256 bytes), for
    /// [`Target::read`]: separate, so that the copy can go in the drawing's submission.
    pub fn copy(&self, gpu: &Gpu, encoder: &mut wgpu::CommandEncoder) -> wgpu::Buffer {
        let row = self.padded_row();
        let buffer = gpu.device().create_buffer(&wgpu::BufferDescriptor {
            label: Some("picture readback"),
            size: u64::from(row) * u64::from(self.size[1]),
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        encoder.copy_texture_to_buffer(
            self.texture.as_image_copy(),
            wgpu::TexelCopyBufferInfo {
                buffer: &buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(row),
                    rows_per_image: None,
                },
            },
            self.texture.size(),
        );
        buffer
    }

    /// Waits for `buffer` (from [`Target::copy`], submitted) and returns the picture,
    /// RGBA8 rows top to bottom, without the padding.
    pub fn read(&self, gpu: &Gpu, buffer: &wgpu::Buffer) -> Result<Image> {
        let (row, width) = (self.padded_row() as usize, self.size[0] as usize * 4);
        let rgba = gpu
            .device
            .read(buffer, buffer.size(), "the picture", |view| {
                let mut rgba = Vec::with_capacity(width * self.size[1] as usize);
                for r in view.chunks_exact(row) {
                    rgba.extend_from_slice(&r[..width]);
                }
                rgba
            })?;
        Ok(Image {
            width: self.size[0],
            height: self.size[1],
            rgba,
        })
    }

    fn padded_row(&self) -> u32 {
        (self.size[0] * 4).next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT)
    }
}

/// Refuses a picture side of 0 or past the device's `max_texture_dimension_2d`.
pub fn check_size(size: [u32; 2], limits: &wgpu::Limits) -> Result<()> {
    let most = limits.max_texture_dimension_2d;
    if size.iter().any(|&s| s == 0 || s > most) {
        return Err(Error::Invalid(format!(
            "picture size {}x{}: each side must be 1 to {most} pixels on this device",
            size[0], size[1]
        )));
    }
    Ok(())
}
