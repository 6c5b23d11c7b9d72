//! What both rasterisers' shaders take from a [`View`] and a [`Style`] ([`ViewStyle`]), and
//! the colours' WGSL (`shaders/shared/palette.wgsl`, whose CPU twin is [`Palette`]).

// What the other files of this module take from here, as before the two renderers shared it.
pub(super) use crate::render::{Palette, Style, View};

/// The strokes' colours, put before each rasteriser's shader.
pub(super) const PALETTE: &str = include_str!("../../../shaders/shared/palette.wgsl");

/// Twin of `ViewStyle` in `shaders/shared/palette.wgsl`, what both rasterisers' shaders
/// take from a view and a style: the palette (1 and `solid` for one colour, 0 for the
/// hues), data to pixels (`(p - centre) * scale + half`, y down), half the line width.
#[repr(C)]
#[derive(Debug, Clone, Copy, Default, bytemuck::Pod, bytemuck::Zeroable)]
pub(super) struct ViewStyle {
    solid: [f32; 4],
    centre: [f32; 2],
    scale: [f32; 2],
    half: [f32; 2],
    pub(super) radius: f32,
    palette: u32,
}

const _: () = assert!(size_of::<ViewStyle>() == 48);

impl ViewStyle {
    pub(super) fn of(view: &View, style: &Style) -> Self {
        let (palette, solid) = match style.palette {
            Palette::Hues => (0, [0.0; 4]),
            Palette::Solid(c) => (1, c),
        };
        ViewStyle {
            centre: view.centre.map(|c| c as f32),
            scale: [view.scale as f32, -view.scale as f32],
            half: view.size.map(|s| 0.5 * s as f32),
            radius: 0.5 * style.line_width,
            palette,
            solid,
        }
    }
}
