// Hermite evaluation at given parameters: one invocation per query. Its CPU counterpart is
// `at` in src/cpu.rs (in f64); the queries are packed by `pack_at` in src/gpu/layout.rs,
// which has already wrapped (periodic) or clamped each parameter in f64.
//
// `shader(dim)` in src/gpu/pipelines.rs puts the same prelude before this file as before
// eval.wgsl (`Vec`, `node_point`/`node_slope`/`node_step`, `Element`, `ELEMENTS`, `element`, `store`,
// `TILE`).
//
// A knot and a parameter are each an f32 pair (hi, lo) whose sum is the f64 value: the
// segment is found by a binary search comparing pairs, and u = (t - x_k) / h is formed
// from differences of pairs, so that a parameter at 1e4 in a segment 1e-2 long keeps its
// place (a single f32 would round it by about 5e-4, 5 % of that segment).

override DERIVATIVES: u32 = 0u;  // the order of derivatives written besides positions

// A query outside its spline's knots under `Extrapolate::Nan` (`layout::OUTSIDE`).
const OUTSIDE: u32 = 0xffffffffu;

// Twin of `Params` in src/gpu/layout.rs (its `segments` field counts queries here).
struct Params {
    queries: u32,
    runs: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
// Per node, its point, slope and step to the next node (layout::node_fields), in vec4s.
@group(0) @binding(1) var<storage, read> nodes: array<vec4<f32>>;
// Per node its knot as (hi, lo).
@group(0) @binding(2) var<storage, read> knots: array<vec2<f32>>;
// Per query the bits of t as (hi, lo), or OUTSIDE twice; then per run of a spline's
// queries (first query, query count), (the spline's first node, its node count); then per
// block of TILE queries the run of its first, and the last run, two an entry.
@group(0) @binding(3) var<storage, read> queries: array<vec2<u32>>;
@group(0) @binding(4) var<storage, read_write> points: array<Element>;
@group(0) @binding(5) var<storage, read_write> derivatives: array<Element>;
@group(0) @binding(6) var<storage, read_write> second_derivatives: array<Element>;

// a <= b for (hi, lo) pairs: hi is the rounded value, so pairs order as their sums do.
fn at_most(a: vec2<f32>, b: vec2<f32>) -> bool {
    return a.x < b.x || (a.x == b.x && a.y <= b.y);
}


// A segment as evaluation needs it: its first and last knot, h, p0, p1 - p0, h m0, h m1.
struct Piece {
    x: vec2<f32>,
    end: vec2<f32>,
    h: f32,
    p0: Vec,
    dp: Vec,
    d0: Vec,
    d1: Vec,
}

fn piece(n: u32) -> Piece {
    let a = knots[n];
    let b = knots[n + 1u];
    let h = (b.x - a.x) + (b.y - a.y);
    return Piece(a, b, h, node_point(n), node_step(n), h * node_slope(n), h * node_slope(n + 1u));
}

// The last segment in start..count-1 of the spline from node `first` whose first knot is
// at most t (the end segments continue beyond the knots).
fn find(first: u32, count: u32, t: vec2<f32>, start: u32) -> u32 {
    var lo = start;
    var hi = count - 2u;
    while lo < hi {
        let mid = (lo + hi + 1u) / 2u;
        if at_most(knots[first + mid], t) {
            lo = mid;
        } else {
            hi = mid - 1u;
        }
    }
    return lo;
}

// Query i, at parameter t, on segment s.
fn evaluate(i: u32, t: vec2<f32>, s: Piece) {
    let u = ((t.x - s.x.x) + (t.y - s.x.y)) / s.h;
    let inv_h = 1.0 / s.h;
    // p0 + H3 (p1 - p0) + H1 d0 + H2 d1, H1 = u (u - 1)^2, H2 = u^2 (u - 1), H3 = u^2 (3 - 2u).
    let v = u - 1.0;
    var value = s.p0 + (u * u * (3.0 - 2.0 * u)) * s.dp + (u * v * v) * s.d0 + (u * u * v) * s.d1;
    if u < 0.0 || u > 1.0 {
        // Beyond the segment, in powers of u by Horner's rule: far out the weights grow as
        // u^3 and overflow f32 (u near 5e12) before the value they cancel down to does;
        // here each partial sum is at most about the value's size.
        let c2 = 3.0 * s.dp - 2.0 * s.d0 - s.d1;
        let c3 = s.d0 + s.d1 - 2.0 * s.dp;
        value = s.p0 + u * (s.d0 + u * (c2 + u * c3));
    }
    var derivative = Vec(0.0);
    var second = Vec(0.0);
    if DERIVATIVES >= 1u {
        // H3' = 6u (1 - u), H1' = (u - 1)(3u - 1), H2' = u (3u - 2).
        derivative = ((6.0 * u * (1.0 - u)) * s.dp + (v * (3.0 * u - 1.0)) * s.d0
            + (u * (3.0 * u - 2.0)) * s.d1) * inv_h;
    }
    if DERIVATIVES >= 2u {
        // H3'' = 6 - 12u, H1'' = 6u - 4, H2'' = 6u - 2.
        second = ((6.0 - 12.0 * u) * s.dp + (6.0 * u - 4.0) * s.d0 + (6.0 * u - 2.0) * s.d1)
            * inv_h * inv_h;
    }
    store(i, value, derivative, second);
}

// NaN for query i (outside its spline's knots under `Extrapolate::Nan`).
fn store_nan(i: u32) {
    let nan = Vec(bitcast<f32>(0x7fc00000u));
    store(i, nan, nan, nan);
}

// Entry b of the block index.
fn block_run(b: u32) -> u32 {
    let entry = queries[params.queries + 2u * params.runs + b / 2u];
    return select(entry.x, entry.y, (b & 1u) != 0u);
}

// The run that query i is in: the last whose first query is at most i, searched between
// the runs of its block's first query and the next block's (most often the same one).
fn run_of(i: u32) -> u32 {
    let b = i / TILE;
    var lo = block_run(b);
    var hi = block_run(b + 1u);
    while lo < hi {
        let mid = (lo + hi + 1u) / 2u;
        if queries[params.queries + 2u * mid].x <= i {
            lo = mid;
        } else {
            hi = mid - 1u;
        }
    }
    return lo;
}

// One invocation per query: for real GPUs, where neighbouring invocations read and write
// neighbouring queries.
@compute @workgroup_size(TILE)
fn at(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= params.queries {
        return;
    }
    let q = queries[i];
    if q.x == OUTSIDE {
        store_nan(i);
        return;
    }
    let spline = queries[params.queries + 2u * run_of(i) + 1u];
    let t = vec2<f32>(bitcast<f32>(q.x), bitcast<f32>(q.y));
    evaluate(i, t, piece(spline.x + find(spline.x, spline.y, t, 0u)));
}

// One invocation per run of one spline's queries, walking them in order and loading a
// segment only when a query leaves the current one (a forward search, else a search from
// the spline's start): for CPU adapters, where each per-query load of `at` is a gather
// across SIMD lanes, as `eval_lanes` is to `eval`. Sorted parameters load each segment once.
@compute @workgroup_size(TILE)
fn at_lanes(@builtin(global_invocation_id) id: vec3<u32>) {
    let r = id.x;
    if r >= params.runs {
        return;
    }
    let run = queries[params.queries + 2u * r];
    let spline = queries[params.queries + 2u * r + 1u];
    let first = spline.x;
    let count = spline.y;
    var k = 0u;
    var s = piece(first);
    for (var j = 0u; j < run.y; j++) {
        let i = run.x + j;
        let q = queries[i];
        if q.x == OUTSIDE {
            store_nan(i);
            continue;
        }
        let t = vec2<f32>(bitcast<f32>(q.x), bitcast<f32>(q.y));
        let before = !at_most(s.x, t);
        if before || (k + 2u < count && at_most(s.end, t)) {
            let next = find(first, count, t, select(k + 1u, 0u, before));
            if next != k {
                k = next;
                s = piece(first + k);
            }
        }
        evaluate(i, t, s);
    }
}
