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
// In a segment's count: its samples were placed at uniform steps (the fallback).
const UNIFORM: u32 = 0x80000000u;
// Twins of DENSITY_STEPS, TRIES, SPREAD and MAX_PER_SEGMENT in src/sampling/tolerance.rs.
const STEPS: u32 = 16u;
const TRIES: u32 = 24u;
const SPREAD: f32 = 0.0080187537;
const MAX_PER_SEGMENT: u32 = 65536u;
// The loop iterations one invocation may take. llvmpipe ends every loop of an invocation
// once 65 535 iterations have passed in all its loops together, and counts them per SIMD
// vector (up to the sum over its 8 lanes), so a lane keeps under 1/8 of that; a real GPU's
// watchdog wants bounded invocations too. A segment whose search would take more is
// deferred: `count` says so, and the host places and evaluates that segment itself.
const LANE_WORK: u32 = 8000u;
// What `decide` returns for such a segment, and its mark in `counts` (`place` skips it).
const DEFERRED: u32 = 0x7fffffffu;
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
// Per segment its sample count (the final knot included for a spline's last) | UNIFORM,
// or HOST.
@group(0) @binding(3) var<storage, read_write> counts: array<u32>;
// The counts, then the scan's result: per segment its first sample, then the total.
@group(0) @binding(4) var<storage, read_write> starts: array<u32>;
// `count`: [0] !g for the first segment g that needs more than MAX_PER_SEGMENT samples,
// or 0; [1] 1 where a segment's search would run past LANE_WORK, or 0.
@group(0) @binding(5) var<storage, read_write> flags: array<atomic<u32>, 2>;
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
// stays within f32's range; below 1 it can only underflow, where every piece fails and the
// count falls back to uniform steps, which pass.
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

// sqrt(|c''⊥(u)|): the density whose integral places the samples.
fn density(l: Local, u: f32) -> f32 {
    let a = d2(l, u);
    let aa = vdot(a, a);
    if DIM == 1u {
        return sqrt(sqrt(aa));
    }
    let t = d1(l, u);
    let tt = vdot(t, t);
    var normal = aa;
    if tt > 0.0 {
        let at = vdot(a, t);
        normal = max(aa - at * at / tt, 0.0);
    }
    return sqrt(sqrt(normal));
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

// The square of the bound on the distance between the piece [a, b] and its chord: the
// bound of `bound_ratio` in src/sampling/tolerance.rs, formed here with divisions and
// square roots (the forward check evaluates d · c' where d · c'' vanishes, where the CPU
// uses that quadratic's minimum in closed form): the same value but for rounding.
fn bound_squared(l: Local, a: End, b: End) -> f32 {
    let delta = b.u - a.u;
    let k = delta * delta;
    let full = k * spread(sqrt(vdot(a.d2, a.d2)), sqrt(vdot(b.d2, b.d2)));
    if DIM == 1u {
        return full * full;
    }
    let d = b.point - a.point;
    let dd = vdot(d, d);
    if !(dd > 0.0) {
        return full * full;
    }
    let ga = vdot(d, a.d2);
    let gb = vdot(d, b.d2);
    var lowest = min(vdot(d, a.d1), vdot(d, b.d1));
    if (ga < 0.0) != (gb < 0.0) && ga != gb {
        lowest = min(lowest, vdot(d, d1(l, a.u + delta * ga / (ga - gb))));
    }
    if lowest < 0.0 {
        return full * full;
    }
    let inverse = 1.0 / dd;
    let normal = k * spread(perp(a.d2, d, inverse, ga), perp(b.d2, d, inverse, gb));
    return normal * normal;
}

// The density's cumulative integral at the ends of the STEPS steps, each step at the
// larger of the density at its two ends, as in `Local::place`; filled by `integral`.
var<private> cumulative: array<f32, 17>;

// The density's integral over [0, 1], its steps' cumulative ends kept in `cumulative`.
fn integral(l: Local) -> f32 {
    var left = density(l, 0.0);
    var sum = 0.0;
    cumulative[0] = 0.0;
    work += STEPS;
    for (var i = 0u; i < STEPS; i++) {
        let right = density(l, f32(i + 1u) / f32(STEPS));
        sum += max(left, right) / f32(STEPS);
        cumulative[i + 1u] = sum;
        left = right;
    }
    return sum;
}

// The samples of a segment in order, at equal steps of the density's piecewise-linear
// integral (as `Cumulative::invert` in src/sampling/tolerance.rs: the goal `(total / n) j` falls in the
// first step whose cumulative end reaches it, the last step taking any rounding beyond),
// or at uniform steps. `count` and `place` both take their u from `next_u`, so that the
// samples `place` writes are those `count` checked.
struct Walk {
    n: u32,
    uniform: bool,
    // The integral's share of each sample: its total over n.
    each: f32,
    // The next sample, and the step it is looked for in.
    j: u32,
    i: u32,
}

fn walk(n: u32, uniform: bool, total: f32) -> Walk {
    return Walk(n, uniform, total / f32(n), 1u, 0u);
}

// The u of sample w.j (1 <= j < n; 1 for j >= n: the segment's end), and on to the next.
fn next_u(w: ptr<function, Walk>) -> f32 {
    let j = (*w).j;
    (*w).j = j + 1u;
    if j >= (*w).n {
        return 1.0;
    }
    if (*w).uniform {
        return f32(j) / f32((*w).n);
    }
    let goal = (*w).each * f32(j);
    loop {
        if goal <= cumulative[(*w).i + 1u] || (*w).i + 1u >= STEPS {
            break;
        }
        (*w).i += 1u;
        work += 1u;
    }
    let lo = cumulative[(*w).i];
    let hi = cumulative[(*w).i + 1u];
    var within = 0.0;
    if hi > lo {
        within = clamp((goal - lo) / (hi - lo), 0.0, 1.0);
    }
    return min((f32((*w).i) + within) / f32(STEPS), 1.0);
}

// The square of the largest bound over the pieces of n samples (their chords' distance to
// the curve); the walk stops at the first piece past `stop` (a square too).
fn worst_piece(l: Local, n: u32, total: f32, stop: f32) -> f32 {
    var w = walk(n, false, total);
    var a = end_at(l, 0.0);
    var worst = 0.0;
    for (var j = 0u; j < n; j++) {
        let b = end_at(l, next_u(&w));
        worst = max(worst, bound_squared(l, a, b));
        a = b;
        work += 1u;
        if worst > stop {
            break;
        }
    }
    return worst;
}

// The segment's sample count | UNIFORM, or 0 where it needs more than MAX_PER_SEGMENT:
// the first count that passes of the density's and those after it, each grown from the
// last by the root of its first failing piece's excess (at least by one, at most
// twofold), each walk stopping at that piece, as `Local::place` does.
// `l` is scaled by `scale()`.
fn decide(l: Local) -> u32 {
    let total = integral(l);
    let t = params.tolerance * scale();
    let squared = t * t;
    var n = max(u32(ceil(total / sqrt(8.0 * t))), 1u);
    for (var tries = 0u; tries < TRIES; tries++) {
        if n > MAX_PER_SEGMENT {
            break;
        }
        if work + n > LANE_WORK {
            return DEFERRED;
        }
        let w = worst_piece(l, n, total, squared);
        if w <= squared {
            return checked_count(n);
        }
        let grown = u32(ceil(f32(n) * min(sqrt(sqrt(w / squared)), 2.0)));
        n = max(grown, n + 1u);
    }
    let most = sqrt(max(vdot(d2(l, 0.0), d2(l, 0.0)), vdot(d2(l, 1.0), d2(l, 1.0))));
    let uniform = max(u32(ceil(sqrt(most / (8.0 * t)))), 1u);
    if !(f32(uniform) <= f32(MAX_PER_SEGMENT)) {
        return 0u;
    }
    return checked_count(uniform) | UNIFORM;
}

// n, or DEFERRED where placing n samples would take `place` past LANE_WORK.
fn checked_count(n: u32) -> u32 {
    if n + 4u * STEPS > LANE_WORK {
        return DEFERRED;
    }
    return n;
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
    var decided = decide(scaled(l, scale()));
    if decided == 0u {
        atomicMax(&flags[0], ~g);
        decided = 1u;
    } else if (decided & ~UNIFORM) == DEFERRED {
        // The host places this one and writes its count into `starts` before the scan.
        atomicMax(&flags[1], 1u);
        counts[g] = HOST;
        starts[g] = 0u;
        return;
    }
    let samples = (decided & ~UNIFORM) + select(0u, 1u, l.last);
    counts[g] = samples | (decided & UNIFORM);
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
    let uniform = (counts[g] & UNIFORM) != 0u;
    // The samples before the final knot.
    let n = end - start - select(0u, 1u, l.last);
    var total = 0.0;
    if !uniform {
        total = integral(scaled(l, scale()));
    }
    var w = walk(n, uniform, total);
    // Samples before the window are walked past, not written.
    for (var j = 0u; j < hi - start; j++) {
        var u = 0.0;
        if j > 0u {
            u = next_u(&w);
        }
        if j + start >= lo {
            emit(l, j + start - params.first, u);
        }
    }
}
