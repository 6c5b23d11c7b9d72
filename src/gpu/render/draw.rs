//! One draw's whole context ([`Draw`]): the device, the target, the samples and how they
//! are mapped and stroked, handed to [`super::Renderer::draw`] and on to the rasteriser it
//! chooses.

use super::spans::Spans;
use super::view::{Style, View};
use crate::error::{Error, Result};

/// What one [`super::Renderer::draw`] draws, where and how.
#[derive(Debug, Clone, Copy)]
pub struct Draw<'a> {
    /// The device the renderer, the points and the target were made on.
    pub device: &'a wgpu::Device,
    /// Its queue: the tile rasteriser submits its binning and compositing there.
    pub queue: &'a wgpu::Queue,
    /// The texture view drawn into, of the format the renderer was made for and of
    /// `view`'s size.
    pub target: &'a wgpu::TextureView,
    /// Fills the target first (e.g. white); `None` draws over what is there.
    pub clear: Option<wgpu::Color>,
    /// The positions, laid out as `spans`' layout says: `dim` f32 per sample, as a
    /// [`Resident`](crate::gpu::Resident)'s are; `VERTEX` usage for triangles, `STORAGE`
    /// for tiles, as a `Resident`'s has.
    pub points: &'a wgpu::Buffer,
    /// Which spline each sample belongs to.
    pub spans: &'a Spans,
    /// Data to pixels.
    pub view: &'a View,
    /// The strokes' width and colours.
    pub style: &'a Style,
}

impl Draw<'_> {
    /// Refuses a points buffer too small for the spans.
    pub(super) fn check(&self) -> Result<()> {
        let spans = self.spans;
        let (n, bytes) = (spans.samples as u64, (spans.samples * spans.dim * 4) as u64);
        if n > 0 && self.points.size() < bytes {
            return Err(Error::Invalid(format!(
                "the points buffer holds {} bytes, {n} samples of dim {} need {bytes}",
                self.points.size(),
                spans.dim,
            )));
        }
        Ok(())
    }

    /// Begins the render pass onto the target, loading it with `load`.
    pub(super) fn pass<'e>(
        &self,
        encoder: &'e mut wgpu::CommandEncoder,
        label: &str,
        load: wgpu::LoadOp<wgpu::Color>,
    ) -> wgpu::RenderPass<'e> {
        encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some(label),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: self.target,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load,
                    store: wgpu::StoreOp::Store,
                },
            })],
            ..Default::default()
        })
    }

    /// The load that clears the target if asked, else keeps it.
    pub(super) fn load(&self) -> wgpu::LoadOp<wgpu::Color> {
        self.clear.map_or(wgpu::LoadOp::Load, wgpu::LoadOp::Clear)
    }
}
