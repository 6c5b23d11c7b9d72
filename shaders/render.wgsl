// Strokes: one instance per polyline segment (samples i and i + 1), expanded in the vertex
// shader into a quad around the segment, shaded in the fragment shader by the distance to
// the segment (a capsule: round caps, so a polyline's joins are round), with a box-filter
// falloff over one pixel for anti-aliasing and alpha blending. The samples come straight
// from the evaluator's buffers, read as instance-step vertex input; `span` marks the last
// sample of each spline, whose instance would join two splines and is dropped.

struct Frame {
    // Data coordinates to pixels (y down): (p - centre) * scale + half.
    centre: vec2<f32>,
    scale: vec2<f32>,
    half: vec2<f32>,
    // The target's size in pixels.
    size: vec2<f32>,
    // Half the line width, in pixels.
    radius: f32,
    // 0: a colour per spline (hues a golden angle apart); 1: `solid` for all.
    palette: u32,
    solid: vec4<f32>,
}

@group(0) @binding(0) var<uniform> frame: Frame;

// The top bit of a sample's span word: the last sample of its spline.
const LAST: u32 = 0x80000000u;

struct Stroke {
    @builtin(position) position: vec4<f32>,
    // The fragment in the segment's frame, in pixels: along from sample i, and across.
    @location(0) local: vec2<f32>,
    @location(1) @interpolate(flat) len: f32,
    @location(2) @interpolate(flat) colour: vec4<f32>,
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

// hsl(h, 70 %, 40 %) with h = spline * 137.507764° (what the SVG output uses).
fn spline_colour(spline: u32) -> vec4<f32> {
    if frame.palette == 1u {
        return frame.solid;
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

fn expand(a: vec2<f32>, b: vec2<f32>, span: u32, corner: u32) -> Stroke {
    var out: Stroke;
    if (span & LAST) != 0u {
        // Outside the clip volume: the quad is dropped before rasterisation.
        out.position = vec4<f32>(2.0, 2.0, 2.0, 1.0);
        return out;
    }
    let pa = (a - frame.centre) * frame.scale + frame.half;
    let pb = (b - frame.centre) * frame.scale + frame.half;
    let d = pb - pa;
    let len = length(d);
    var u = vec2<f32>(1.0, 0.0);
    if len > 1e-6 {
        u = d / len;
    }
    let n = vec2<f32>(-u.y, u.x);
    // Half the width and the filter's half pixel, and a little slack.
    let r = frame.radius + 1.0;
    let along = select(-r, len + r, (corner & 1u) != 0u);
    let across = select(-r, r, (corner & 2u) != 0u);
    let p = pa + u * along + n * across;
    out.position = vec4<f32>(p.x / frame.size.x * 2.0 - 1.0, 1.0 - p.y / frame.size.y * 2.0, 0.0, 1.0);
    out.local = vec2<f32>(along, across);
    out.len = len;
    out.colour = spline_colour(span & ~LAST);
    return out;
}

// Dims 2 to 4: x and y of samples i and i + 1.
@vertex
fn vs_xy(
    @builtin(vertex_index) corner: u32,
    @location(0) a: vec2<f32>,
    @location(1) b: vec2<f32>,
    @location(2) span: u32,
) -> Stroke {
    return expand(a, b, span, corner);
}

// Dim 1: the graph (t, x), t from its own buffer.
@vertex
fn vs_graph(
    @builtin(vertex_index) corner: u32,
    @location(0) ta: f32,
    @location(1) tb: f32,
    @location(2) xa: f32,
    @location(3) xb: f32,
    @location(4) span: u32,
) -> Stroke {
    return expand(vec2<f32>(ta, xa), vec2<f32>(tb, xb), span, corner);
}

@fragment
fn fs_stroke(in: Stroke) -> @location(0) vec4<f32> {
    // Distance from the pixel's centre to the segment [0, len] of the along axis.
    let beyond = max(max(-in.local.x, in.local.x - in.len), 0.0);
    let dist = length(vec2<f32>(beyond, in.local.y));
    // The band [-radius, radius] across, filtered by a one-pixel box: the overlap of
    // [dist - 1/2, dist + 1/2] with it.
    let cover = clamp(min(frame.radius, dist + 0.5) - max(-frame.radius, dist - 0.5), 0.0, 1.0);
    if cover <= 0.0 {
        discard;
    }
    return vec4<f32>(in.colour.rgb, in.colour.a * cover);
}
