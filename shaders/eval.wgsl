// Hermite evaluation of a chunk of segments: S samples per segment, plus the final knot
// of every spline whose last segment is in the chunk. Its CPU twins: `eval` in
// src/gpu/twin.rs (same tables, same index arithmetic) and `fast` in src/cpu.rs.
//
// `shader(dim)` in src/gpu/pipelines.rs puts a prelude before this file: `DIM` (coordinates
// per point), `TILE` (segments per workgroup and the workgroup size, from `TILE` in
// src/gpu/layout.rs), `Vec` (a point: f32 or vecDIM<f32>), `node_point`, `node_slope`
// and `node_step` (a node's fields out of its vec4 records), the output's `Element` type, how many
// make a sample (`ELEMENTS`) and `element(v, c)`, and `Pair` (two points in one vector where
// they fit) with `low`/`high`. WGSL cannot choose a type by override
// constant, llvmpipe pays per store rather than per component, and the arithmetic should
// cover DIM components without relying on the driver to drop the others: so the prelude
// fixes them per dim.
//
// Two shapes of one kernel. `eval`, for real GPUs: each workgroup stages a tile of TILE
// consecutive segments in workgroup memory, then writes the tile's S·TILE contiguous
// samples with neighbouring invocations on neighbouring samples (coalesced), the bases
// from a table shared by all. `eval_lanes`, for CPU adapters: one invocation per segment.

override SAMPLES: u32 = 16u;     // S, samples per segment
override DERIVATIVES: u32 = 0u;  // the order of derivatives written besides positions: 0, 1, 2

const LAST_SEGMENT: u32 = 0x80000000u;

// Twin of `Params` in src/gpu/layout.rs.
struct Params {
    segments: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
// Per node, its point, slope and step to the next node (layout::node_fields), in vec4s.
@group(0) @binding(1) var<storage, read> nodes: array<vec4<f32>>;
// Per segment: its first node | LAST_SEGMENT for a spline's last, and the bits of its h.
@group(0) @binding(2) var<storage, read> segments: array<vec2<u32>>;
// For j = 0..=S: table[3j] = (H0, H1, H2, H3)(j/S), table[3j + 1] and table[3j + 2] their
// first and second derivatives.
@group(0) @binding(3) var<storage, read> table: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read_write> points: array<Element>;
@group(0) @binding(5) var<storage, read_write> derivatives: array<Element>;
@group(0) @binding(6) var<storage, read_write> second_derivatives: array<Element>;

// A node's point and slope.
// What evaluating a segment needs: p0, p1 - p0, d0 = h m0, d1 = h m1, 1/h, the index of
// its first sample, and whether it ends its spline.
struct Segment {
    p0: Vec,
    dp: Vec,
    d0: Vec,
    d1: Vec,
    inv_h: f32,
    first: u32,
    last: bool,
}

fn segment(g: u32) -> Segment {
    let entry = segments[g];
    let n = entry.x & ~LAST_SEGMENT;
    let h = bitcast<f32>(entry.y);
    // Every spline finished before this segment added one final sample.
    let first = g * SAMPLES + (n - g);
    // p1 - p0 is the node's packed step, formed in f64: subtracting two rounded points
    // would lose the digits that close points far from zero share.
    return Segment(node_point(n), node_step(n), h * node_slope(n), h * node_slope(n + 1u),
        1.0 / h, first, (entry.x & LAST_SEGMENT) != 0u);
}

// (H0, H1, H2, H3)(u), as `bases` in src/basis.rs, factored:
// H1 = u (u - 1)², H2 = u² (u - 1), H3 = u² (3 - 2u), H0 = 1 - H3.
fn bases(u: f32) -> vec4<f32> {
    let v = u - 1.0;
    let uv = u * v;
    let h3 = u * u * (3.0 - 2.0 * u);
    return vec4<f32>(1.0 - h3, uv * v, uv * u, h3);
}

// Their derivatives, as `bases_d1` in src/basis.rs:
// H1' = (u - 1)(3u - 1), H2' = u (3u - 2), H3' = 6u (1 - u), H0' = -H3'.
fn bases_d1(u: f32) -> vec4<f32> {
    let h3 = 6.0 * u * (1.0 - u);
    return vec4<f32>(-h3, (u - 1.0) * (3.0 * u - 1.0), u * (3.0 * u - 2.0), h3);
}

// H0 p0 + H1 d0 + H2 d1 + H3 p1 with H0 = 1 - H3 folded in: p0 + H3 (p1 - p0) + H1 d0 + H2 d1
// (three multiply-adds a coordinate, and exact where p1 = p0). Twin of `fast` in src/cpu.rs.
fn hermite(w: vec4<f32>, s: Segment) -> Vec {
    return s.p0 + w.w * s.dp + w.y * s.d0 + w.z * s.d1;
}

// Its derivative with respect to x (H0' = -H3'): (H3' (p1 - p0) + H1' d0 + H2' d1) / h.
fn hermite_d1(dw: vec4<f32>, s: Segment) -> Vec {
    return (dw.w * s.dp + dw.y * s.d0 + dw.z * s.d1) * s.inv_h;
}

// The second derivative (H0'' = -H3''): (H3'' (p1 - p0) + H1'' d0 + H2'' d1) / h / h.
fn hermite_d2(ddw: vec4<f32>, s: Segment) -> Vec {
    return (ddw.w * s.dp + ddw.y * s.d0 + ddw.z * s.d1) * s.inv_h * s.inv_h;
}

// (H0'', H1'', H2'', H3'')(u), as `bases_d2` in src/basis.rs.
fn bases_d2(u: f32) -> vec4<f32> {
    let h3 = 6.0 - 12.0 * u;
    return vec4<f32>(-h3, 6.0 * u - 4.0, 6.0 * u - 2.0, h3);
}


// One sample at parameter u, its bases computed (eval_lanes and the final knots).
fn sample_at(s: Segment, sample: u32, u: f32) {
    var derivative = Vec(0.0);
    var second = Vec(0.0);
    if DERIVATIVES >= 1u {
        derivative = hermite_d1(bases_d1(u), s);
    }
    if DERIVATIVES >= 2u {
        second = hermite_d2(bases_d2(u), s);
    }
    store(sample, hermite(bases(u), s), derivative, second);
}

// What the samples of `eval` read of a staged segment: p0 and p1 - p0, d0 and d1 in a
// `Pair` each (on lavapipe a workgroup-memory read is a loop over the SIMD lanes, one
// per vector, so two reads rather than four).
struct Staged {
    p: Pair,
    d: Pair,
    inv_h: f32,
    first: u32,
}

var<workgroup> tile: array<Staged, TILE>;

@compute @workgroup_size(TILE)
fn eval(@builtin(workgroup_id) wg: vec3<u32>, @builtin(local_invocation_index) i: u32) {
    let first_segment = wg.x * TILE;
    let count = min(TILE, params.segments - first_segment);
    var own: Segment;
    if i < count {
        own = segment(first_segment + i);
        tile[i] = Staged(Pair(own.p0, own.dp), Pair(own.d0, own.d1), own.inv_h, own.first);
    }
    workgroupBarrier();
    // Where S divides TILE, an invocation's samples all sit at one j = i mod S: its bases
    // are read once, not once a sample (on lavapipe each table read is a loop over the
    // SIMD lanes, dearer than the arithmetic it feeds). The condition is a constant.
    let hoisted = TILE % SAMPLES == 0u;
    let j0 = i % SAMPLES;
    var w = table[3u * j0];
    var dw = table[3u * j0 + 1u];
    var ddw = table[3u * j0 + 2u];
    for (var r = i; r < count * SAMPLES; r += TILE) {
        let l = r / SAMPLES;
        let j = r - l * SAMPLES;
        let t = tile[l];
        let s = Segment(low(t.p), high(t.p), low(t.d), high(t.d), t.inv_h, t.first, false);
        if !hoisted {
            w = table[3u * j];
            dw = table[3u * j + 1u];
            ddw = table[3u * j + 2u];
        }
        var derivative = Vec(0.0);
        var second = Vec(0.0);
        if DERIVATIVES >= 1u {
            derivative = hermite_d1(dw, s);
        }
        if DERIVATIVES >= 2u {
            second = hermite_d2(ddw, s);
        }
        store(s.first + j, hermite(w, s), derivative, second);
    }
    // The final knot (u = 1) of a spline whose last segment is here.
    if i < count && own.last {
        sample_at(own, own.first + SAMPLES, 1.0);
    }
}

// One invocation per segment, looping over its S samples: each invocation's stores are
// contiguous but neighbours write S samples apart. On a CPU adapter (lavapipe, whose
// SIMD lanes are the "invocations") this is the fastest shape; real GPUs want `eval`.
@compute @workgroup_size(TILE)
fn eval_lanes(@builtin(global_invocation_id) id: vec3<u32>) {
    let g = id.x;
    if g >= params.segments {
        return;
    }
    let s = segment(g);
    // A trip count fixed at pipeline creation: the compiler may unroll it and fold the
    // bases at each u = j / S into constants. (A table load here would be a gather per lane.)
    for (var j = 0u; j < SAMPLES; j++) {
        sample_at(s, s.first + j, f32(j) * (1.0 / f32(SAMPLES)));
    }
    if s.last {
        sample_at(s, s.first + SAMPLES, 1.0);
    }
}

// The ceiling for `eval_lanes`: the same shape and stores, no loads or arithmetic. The
// values differ from lane to lane, as real output does (llvmpipe's per-lane store loop
// would store a value shared by all lanes more cheaply).
@compute @workgroup_size(TILE)
fn store_only_lanes(@builtin(global_invocation_id) id: vec3<u32>) {
    let g = id.x;
    if g >= params.segments {
        return;
    }
    for (var j = 0u; j < SAMPLES; j++) {
        let sample = g * SAMPLES + j;
        store(sample, Vec(f32(sample)), Vec(0.0), Vec(0.0));
    }
}

// The ceiling for `eval`: the same tiles and the same stores, no loads or arithmetic.
@compute @workgroup_size(TILE)
fn store_only(@builtin(workgroup_id) wg: vec3<u32>, @builtin(local_invocation_index) i: u32) {
    let first_segment = wg.x * TILE;
    let count = min(TILE, params.segments - first_segment);
    let base = first_segment * SAMPLES;
    for (var r = i; r < count * SAMPLES; r += TILE) {
        store(base + r, Vec(f32(base + r)), Vec(0.0), Vec(0.0));
    }
}
