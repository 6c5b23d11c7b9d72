// Sampling within a tolerance, on the device: `count` decides each segment's number of
// samples, `scan_blocks` / `add_blocks` turn the counts into each segment's first sample
// (an exclusive prefix sum, block by block), and `place` writes every sample at its place.
// Its CPU counterpart, in f64, is `Local::place` in src/sampling/tolerance.rs, whose comment proves
// the bound checked here (squared, so that a check takes no square root): every piece
// [a, b] of a segment is within δ² ((λa + λb) / 16 + |λb − λa| / (72 √3)) of its chord,
// λ = |P c''| at a and b, P the projection off the chord where the curve moves forward
// along it (d̂ · c' >= 0 on the piece), else the identity.
//
// The prelude of `place_shader(dim)` in src/gpu/pipelines.rs (the one eval.wgsl has, and
// `vdot`) comes before this file. A node table and segment table are eval.wgsl's.

override DERIVATIVES: u32 = 0u;  // the order of derivatives written besides positions

const LAST_SEGMENT: u32 = 0x80000000u;
// Twins of AIM, GROWTH, SHRINK and SPREAD in src/sampling/tolerance.rs (AIM_ROOT its
// square root, as there).
const AIM: f32 = 0.98;
const AIM_ROOT: f32 = 0.98994946;
const GROWTH: f32 = 2.0;
const SHRINK: f32 = 0.0625;
const SPREAD: f32 = 0.0080187537;
// The loop iterations one invocation may take. llvmpipe ends every loop of an invocation
// once 65 535 iterations have passed in all its loops together, and counts them per SIMD
// vector (up to the sum over its 8 lanes), so a lane keeps under 1/8 of that; a real GPU's
// watchdog wants bounded invocations too. A segment whose walk would take more (its
// pieces tried, passing or not) is deferred: `count` says so, and the host places and
// evaluates that segment itself (and refuses one that needs more than MAX_PER_SEGMENT
// samples, which takes more than this).
const LANE_WORK: u32 = 8000u;
// A deferred segment's mark in `counts` (`place` skips it).
const HOST: u32 = 0x40000000u;

// The loop iterations this invocation has taken (against LANE_WORK).
var<private> work: u32 = 0u;

// Twin of `PlaceParams` in src/gpu/place.rs.
struct Params {
    segments: u32,
    // The window of samples `place` writes: the chunk's samples first..first + count.
    first: u32,
    count: u32,
    // The tolerance the pieces are checked against (`checked_against` in src/sampling/tolerance.rs).
    tolerance: f32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> nodes: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> segments: array<vec2<u32>>;
// Per segment its sample count (the final knot included for a spline's last), or HOST.
@group(0) @binding(3) var<storage, read_write> counts: array<u32>;
// The counts, then the scan's result: per segment its first sample, then the total.
@group(0) @binding(4) var<storage, read_write> starts: array<u32>;
// `count`: 1 where a segment's walk would run past LANE_WORK, or 0.
@group(0) @binding(5) var<storage, read_write> deferred: atomic<u32>;
@group(0) @binding(6) var<storage, read_write> us: array<f32>;
@group(0) @binding(7) var<storage, read_write> points: array<Element>;
@group(0) @binding(8) var<storage, read_write> derivatives: array<Element>;
@group(0) @binding(9) var<storage, read_write> second_derivatives: array<Element>;

// One segment in its local parameter u, in the power basis relative to its first point:
// c(u) = p0 + ((c3 u + c2) u + c1) u (chords are then differences without p0).
struct Local {
    p0: Vec,
    c1: Vec,
    c2: Vec,
    c3: Vec,
    h: f32,
    last: bool,
}

fn local(g: u32) -> Local {
    let entry = segments[g];
    let n = entry.x & ~LAST_SEGMENT;
    let h = bitcast<f32>(entry.y);
    let dp = node_step(n);
    let d0 = h * node_slope(n);
    let d1 = h * node_slope(n + 1u);
    return Local(node_point(n), d0, 3.0 * dp - 2.0 * d0 - d1, d0 + d1 - 2.0 * dp, h,
        (entry.x & LAST_SEGMENT) != 0u);
}

// The segment with c1, c2 and c3 multiplied by `by`. A placement works in units of the
// tolerance where it is over 1 (as `Local::place` in src/sampling/tolerance.rs), so that its square
// stays within f32's range; below 1 it can only underflow, where pieces fail and the walk
// runs long, and is deferred to the host.
fn scaled(l: Local, by: f32) -> Local {
    return Local(l.p0, l.c1 * by, l.c2 * by, l.c3 * by, l.h, l.last);
}

fn scale() -> f32 {
    return min(1.0 / params.tolerance, 1.0);
}

// c(u) - p0.
fn offset(l: Local, u: f32) -> Vec {
    return ((l.c3 * u + l.c2) * u + l.c1) * u;
}

fn at(l: Local, u: f32) -> Vec {
    return l.p0 + offset(l, u);
}

fn d1(l: Local, u: f32) -> Vec {
    return (3.0 * l.c3 * u + 2.0 * l.c2) * u + l.c1;
}

fn d2(l: Local, u: f32) -> Vec {
    return 6.0 * l.c3 * u + 2.0 * l.c2;
}

// The step tried first from u = 0 (`first_step` in src/sampling/tolerance.rs): the length
// of a piece whose bound is AIM of the tolerance `t` where |c''⊥|, the normal component of
// c'' against the tangent c' (|c''| for dim 1), is its value at 0 throughout.
fn first_step(l: Local, t: f32) -> f32 {
    let a = d2(l, 0.0);
    let aa = vdot(a, a);
    var normal = aa;
    if DIM > 1u {
        let v = d1(l, 0.0);
        let vv = vdot(v, v);
        if vv > 0.0 {
            let av = vdot(a, v);
            normal = max(aa - av * av / vv, 0.0);
        }
    }
    return min(sqrt(AIM * 8.0 * t / sqrt(normal)), 1.0);
}

// The factor from a piece's length to the next one tried, from `ratio`, its bound over
// the tolerance, squared (`next_step` in src/sampling/tolerance.rs): at most GROWTH, at
// least SHRINK, SHRINK where the ratio is NaN.
fn next_step(ratio: f32) -> f32 {
    let f = AIM_ROOT / sqrt(sqrt(ratio));
    let g = select(SHRINK, f, f >= SHRINK);
    return select(g, GROWTH, g >= GROWTH);
}

// What a piece bound needs at one end: u, c(u) - p0, c'(u), c''(u).
struct End {
    u: f32,
    point: Vec,
    d1: Vec,
    d2: Vec,
}

fn end_at(l: Local, u: f32) -> End {
    return End(u, offset(l, u), d1(l, u), d2(l, u));
}

// |P v| for P the projection off d (inverse = 1 / d · d, along = d · v), formed as a
// vector.
fn perp(v: Vec, d: Vec, inverse: f32, along: f32) -> f32 {
    let p = v - (along * inverse) * d;
    return sqrt(vdot(p, p));
}

// The bound over δ² of a piece whose |P c''| is la and lb at its ends (`spread` in
// src/sampling/tolerance.rs).
fn spread(la: f32, lb: f32) -> f32 {
    return (la + lb) * (1.0 / 16.0) + abs(lb - la) * SPREAD;
}

// The square of the full bound (P the identity) of a piece whose length squared is `k`,
// formed only where it is used: most pieces take the normal bound.
fn full_squared(a: End, b: End, k: f32) -> f32 {
    let full = k * spread(sqrt(vdot(a.d2, a.d2)), sqrt(vdot(b.d2, b.d2)));
    return full * full;
}

// The square of the bound on the distance between the piece [a, b] and its chord: the
// bound of `bound_ratio` in src/sampling/tolerance.rs, formed here with divisions and
// square roots (the forward check evaluates d · c' where d · c'' vanishes, where the CPU
// uses that quadratic's minimum in closed form): the same value but for rounding.
fn bound_squared(l: Local, a: End, b: End) -> f32 {
    let delta = b.u - a.u;
    let k = delta * delta;
    if DIM == 1u {
        return full_squared(a, b, k);
    }
    let d = b.point - a.point;
    let dd = vdot(d, d);
    if !(dd > 0.0) {
        return full_squared(a, b, k);
    }
    let ga = vdot(d, a.d2);
    let gb = vdot(d, b.d2);
    var lowest = min(vdot(d, a.d1), vdot(d, b.d1));
    if (ga < 0.0) != (gb < 0.0) && ga != gb {
        lowest = min(lowest, vdot(d, d1(l, a.u + delta * ga / (ga - gb))));
    }
    if lowest < 0.0 {
        return full_squared(a, b, k);
    }
    let inverse = 1.0 / dd;
    let normal = k * spread(perp(a.d2, d, inverse, ga), perp(b.d2, d, inverse, gb));
    return normal * normal;
}

// A segment's walk, as `Local::place` in src/sampling/tolerance.rs: from its last sample
// `a`, each piece tried `step` long (to the segment's end where that is nearer), a sample
// where it passes; each next step from the tried piece's bound. `count` and `place` walk
// alike, so that the samples `place` writes are those `count` checked.
struct Walk {
    a: End,
    step: f32,
}

fn begin(l: Local, t: f32) -> Walk {
    return Walk(end_at(l, 0.0), first_step(l, t));
}

// One piece tried: its end's u where it passes (1 at the segment's end), else -1.
fn try_piece(l: Local, w: ptr<function, Walk>, squared: f32) -> f32 {
    let a = (*w).a;
    var u = a.u + (*w).step;
    if (*w).step >= 1.0 - a.u {
        u = 1.0;
    }
    let b = end_at(l, u);
    let bound = bound_squared(l, a, b);
    (*w).step = (u - a.u) * next_step(bound / squared);
    if bound <= squared {
        (*w).a = b;
        return u;
    }
    return -1.0;
}

// The tolerance the pieces are checked against, in the units of `scaled`, and its square.
fn unit() -> f32 {
    return params.tolerance * scale();
}

@compute @workgroup_size(TILE)
fn count(@builtin(global_invocation_id) id: vec3<u32>) {
    let g = id.x;
    if g == 0u {
        starts[params.segments] = 0u;
    }
    if g >= params.segments {
        return;
    }
    let l = local(g);
    let placing = scaled(l, scale());
    let t = unit();
    let squared = t * t;
    var w = begin(placing, t);
    // The samples before the final knot: the first at 0, then each piece that passes
    // short of the end.
    var n = 1u;
    loop {
        if work >= LANE_WORK {
            // The host places this one and writes its count into `starts` before the scan.
            atomicMax(&deferred, 1u);
            counts[g] = HOST;
            starts[g] = 0u;
            return;
        }
        work += 1u;
        let u = try_piece(placing, &w, squared);
        if u == 1.0 {
            break;
        }
        if u >= 0.0 {
            n += 1u;
        }
    }
    let samples = n + select(0u, 1u, l.last);
    counts[g] = samples;
    starts[g] = samples;
}

// Sample `i` of the window at u: its u, position and derivatives.
fn emit(l: Local, i: u32, u: f32) {
    var derivative = Vec(0.0);
    var second = Vec(0.0);
    if DERIVATIVES >= 1u {
        derivative = d1(l, u) / l.h;
    }
    if DERIVATIVES >= 2u {
        second = d2(l, u) / (l.h * l.h);
    }
    us[i] = u;
    store(i, at(l, u), derivative, second);
}

@compute @workgroup_size(TILE)
fn place(@builtin(global_invocation_id) id: vec3<u32>) {
    let g = id.x;
    if g >= params.segments {
        return;
    }
    let start = starts[g];
    let end = starts[g + 1u];
    let lo = max(start, params.first);
    let hi = min(end, params.first + params.count);
    if lo >= hi {
        return;
    }
    if counts[g] == HOST {
        return;
    }
    let l = local(g);
    let placing = scaled(l, scale());
    let t = unit();
    let squared = t * t;
    var w = begin(placing, t);
    // Samples before the window are walked past, not written.
    if start >= lo {
        emit(l, start - params.first, 0.0);
    }
    var j = start + 1u;
    loop {
        if j >= hi || work >= LANE_WORK {
            break;
        }
        work += 1u;
        let u = try_piece(placing, &w, squared);
        if u < 0.0 {
            continue;
        }
        // The segment's end is the next segment's first sample, or the spline's final knot.
        if u == 1.0 && !l.last {
            break;
        }
        if j >= lo {
            emit(l, j - params.first, u);
        }
        j += 1u;
    }
}
