// The strokes' look and colours, put before shaders/render.wgsl and shaders/raster.wgsl by
// src/gpu/render/ (the colours' CPU twin is `Palette::colour` in src/gpu/render/view.rs): hsl(h, 70 %, 40 %) with h = spline * 137.507764° (what the SVG output
// uses) where `palette` is 0, `solid` for every spline where it is 1.

// What both rasterisers take from the view and the style (twin of `ViewStyle` in
// src/gpu/render/view.rs).
struct ViewStyle {
    // The colour of every spline where `palette` is 1.
    solid: vec4<f32>,
    // Data coordinates to pixels (y down): (p - centre) * scale + half.
    centre: vec2<f32>,
    scale: vec2<f32>,
    half: vec2<f32>,
    // Half the line width, in pixels.
    radius: f32,
    // 0: a colour per spline (hues a golden angle apart); 1: `solid` for all.
    palette: u32,
}

fn hue_to_rgb(p: f32, q: f32, t0: f32) -> f32 {
    var t = fract(t0);
    if t < 1.0 / 6.0 {
        return p + (q - p) * 6.0 * t;
    }
    if t < 0.5 {
        return q;
    }
    if t < 2.0 / 3.0 {
        return p + (q - p) * (2.0 / 3.0 - t) * 6.0;
    }
    return p;
}

fn palette_colour(spline: u32, palette: u32, solid: vec4<f32>) -> vec4<f32> {
    if palette == 1u {
        return solid;
    }
    // The golden angle in turns, reduced exactly enough for a few million splines.
    let h = fract(f32(spline % 65536u) * 0.381966011);
    let l = 0.4;
    let s = 0.7;
    let q = l * (1.0 + s);
    let p = 2.0 * l - q;
    return vec4<f32>(
        hue_to_rgb(p, q, h + 1.0 / 3.0),
        hue_to_rgb(p, q, h),
        hue_to_rgb(p, q, h - 1.0 / 3.0),
        1.0,
    );
}
