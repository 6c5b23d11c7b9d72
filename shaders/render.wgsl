// Strokes: one instance per polyline segment (samples i to i + 1), expanded in the vertex
// shader into a quad around the segment, shaded in the fragment shader by the distance to
// the segment, with a box-filter falloff over one pixel for anti-aliasing, and alpha
// blending. The stroke of a polyline is the union of its segments' capsules (round caps
// and joins, as tiny-skia's round-joined strokes): so that neighbouring segments do not
// blend the same pixel twice, a fragment is drawn only by the nearest of the segment and
// its two neighbours, with the distance to that union. The samples come straight from the
// evaluator's buffers as instance-step vertex input, four at a time (i - 1 to i + 2);
// each sample's span word marks the first and last sample of its spline: the instance
// leaving a spline's last sample would join two splines and is dropped.

struct Frame {
    look: ViewStyle,
    // The target's size in pixels.
    size: vec2<f32>,
}

@group(0) @binding(0) var<uniform> frame: Frame;

// The top bits of a sample's span word: the last and the first sample of its spline. The
// other bits are the spline's index.
const LAST: u32 = 0x80000000u;
const FIRST: u32 = 0x40000000u;
// Bits of a stroke's flags: it has a previous segment, a next one.
const HAS_PREV: u32 = 1u;
const HAS_NEXT: u32 = 2u;

struct Stroke {
    @builtin(position) position: vec4<f32>,
    // The fragment in the segment's frame, in pixels: along from sample i, and across.
    @location(0) local: vec2<f32>,
    @location(1) @interpolate(flat) len: f32,
    @location(2) @interpolate(flat) colour: vec4<f32>,
    // The previous segment's first sample and the next one's last, in the same frame.
    @location(3) @interpolate(flat) prev: vec2<f32>,
    @location(4) @interpolate(flat) next: vec2<f32>,
    @location(5) @interpolate(flat) flags: u32,
}

fn pixel(p: vec2<f32>) -> vec2<f32> {
    return (p - frame.look.centre) * frame.look.scale + frame.look.half;
}

// Samples i - 1, i, i + 1 and i + 2 (the first and last are read only where the span
// words say they belong to the same spline), and the span words of i and i + 1.
fn expand(z: vec2<f32>, a: vec2<f32>, b: vec2<f32>, c: vec2<f32>, span: u32, span_b: u32, corner: u32) -> Stroke {
    var out: Stroke;
    if (span & LAST) != 0u {
        // Outside the clip volume: the quad is dropped before rasterisation.
        out.position = vec4<f32>(2.0, 2.0, 2.0, 1.0);
        return out;
    }
    let pa = pixel(a);
    let d = pixel(b) - pa;
    let len = length(d);
    var u = vec2<f32>(1.0, 0.0);
    if len > 1e-6 {
        u = d / len;
    }
    let n = vec2<f32>(-u.y, u.x);
    let pz = pixel(z) - pa;
    let pc = pixel(c) - pa;
    // Half the width and the filter's half pixel (no coverage beyond), with a little slack:
    // every fragment outside the stroke costs, on a software rasteriser most of all.
    let r = frame.look.radius + 0.51;
    let along = select(-r, len + r, (corner & 1u) != 0u);
    let across = select(-r, r, (corner & 2u) != 0u);
    let p = pa + u * along + n * across;
    out.position = vec4<f32>(p.x / frame.size.x * 2.0 - 1.0, 1.0 - p.y / frame.size.y * 2.0, 0.0, 1.0);
    out.local = vec2<f32>(along, across);
    out.len = len;
    out.colour = palette_colour(span & ~(LAST | FIRST), frame.look.palette, frame.look.solid);
    out.prev = vec2<f32>(dot(pz, u), dot(pz, n));
    out.next = vec2<f32>(dot(pc, u), dot(pc, n));
    out.flags = select(HAS_PREV, 0u, (span & FIRST) != 0u) | select(HAS_NEXT, 0u, (span_b & LAST) != 0u);
    return out;
}

// Dims 2 to 4: x and y of samples i - 1 to i + 2.
@vertex
fn vs_xy(
    @builtin(vertex_index) corner: u32,
    @location(0) z: vec2<f32>,
    @location(1) a: vec2<f32>,
    @location(2) b: vec2<f32>,
    @location(3) c: vec2<f32>,
    @location(4) span: u32,
    @location(5) span_b: u32,
) -> Stroke {
    return expand(z, a, b, c, span, span_b, corner);
}

// Dim 1: the graph (t, x), t beside each span word in its own buffer.
@vertex
fn vs_graph(
    @builtin(vertex_index) corner: u32,
    @location(0) tz: f32,
    @location(1) ta: f32,
    @location(2) tb: f32,
    @location(3) tc: f32,
    @location(4) span: u32,
    @location(5) span_b: u32,
    @location(6) xz: f32,
    @location(7) xa: f32,
    @location(8) xb: f32,
    @location(9) xc: f32,
) -> Stroke {
    return expand(vec2<f32>(tz, xz), vec2<f32>(ta, xa), vec2<f32>(tb, xb), vec2<f32>(tc, xc), span, span_b, corner);
}

// The distance from p to the segment [a, b].
fn to_segment(p: vec2<f32>, a: vec2<f32>, b: vec2<f32>) -> f32 {
    let ab = b - a;
    let l2 = dot(ab, ab);
    var t = 0.0;
    if l2 > 0.0 {
        t = clamp(dot(p - a, ab) / l2, 0.0, 1.0);
    }
    return length(p - a - ab * t);
}

@fragment
fn fs_stroke(in: Stroke) -> @location(0) vec4<f32> {
    // Distance from the pixel's centre to the segment [0, len] of the along axis.
    let beyond = max(max(-in.local.x, in.local.x - in.len), 0.0);
    let dist = length(vec2<f32>(beyond, in.local.y));
    // The nearest of the three segments draws the pixel; ties go to the earlier one.
    if (in.flags & HAS_PREV) != 0u && to_segment(in.local, in.prev, vec2<f32>(0.0, 0.0)) <= dist {
        discard;
    }
    if (in.flags & HAS_NEXT) != 0u && to_segment(in.local, vec2<f32>(in.len, 0.0), in.next) < dist {
        discard;
    }
    // The band [-radius, radius] across, filtered by a one-pixel box: the overlap of
    // [dist - 1/2, dist + 1/2] with it.
    let cover = clamp(min(frame.look.radius, dist + 0.5) - max(-frame.look.radius, dist - 0.5), 0.0, 1.0);
    if cover <= 0.0 {
        discard;
    }
    return vec4<f32>(in.colour.rgb, in.colour.a * cover);
}
