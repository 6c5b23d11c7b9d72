// Hermite evaluation of a chunk of segments: S samples per segment, plus the final knot
// of every spline whose last segment is in the chunk. The CPU twin is `fast` in src/cpu.rs.
//
// Each workgroup takes a tile of TILE consecutive segments. Phase 1: invocation i stages
// segment i's control data (p0, p1 - p0, d0 = h m0, d1 = h m1, 1/h, first sample) in workgroup
// memory. Phase 2: the tile's S·TILE samples are contiguous in the output (but for the
// final knots), so invocation i writes samples i, i + TILE, ...: neighbouring invocations
// write neighbouring samples (coalesced), and the bases come from a table shared by all.

override DIM: u32 = 2u;          // coordinates per point, 1 to 4
override SAMPLES: u32 = 16u;     // S, samples per segment
override DERIVATIVES: bool = false;

const TILE: u32 = 64u;
const LAST_SEGMENT: u32 = 0x80000000u;

// Twin of `Params` in src/gpu/layout.rs.
struct Params {
    segments: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
// Per node: DIM point coordinates, DIM slope coordinates, then h of the segment it starts.
@group(0) @binding(1) var<storage, read> nodes: array<f32>;
// Per segment: index of its first node in `nodes`, | LAST_SEGMENT for a spline's last.
@group(0) @binding(2) var<storage, read> segments: array<u32>;
// For j = 0..=S: table[2j] = (H0, H1, H2, H3)(j/S), table[2j + 1] = their derivatives.
@group(0) @binding(3) var<storage, read> table: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read_write> points: array<f32>;
@group(0) @binding(5) var<storage, read_write> derivatives: array<f32>;

var<workgroup> tile_p0: array<vec4<f32>, TILE>;
var<workgroup> tile_d0: array<vec4<f32>, TILE>;
var<workgroup> tile_d1: array<vec4<f32>, TILE>;
var<workgroup> tile_dp: array<vec4<f32>, TILE>;
var<workgroup> tile_inv_h: array<f32, TILE>;
var<workgroup> tile_first: array<u32, TILE>;

fn load(at: u32) -> vec4<f32> {
    var v = vec4<f32>(0.0);
    for (var c = 0u; c < DIM; c++) {
        v[c] = nodes[at + c];
    }
    return v;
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
fn hermite(w: vec4<f32>, p0: vec4<f32>, dp: vec4<f32>, d0: vec4<f32>, d1: vec4<f32>) -> vec4<f32> {
    return p0 + w.w * dp + w.y * d0 + w.z * d1;
}

// Its derivative with respect to u (H0' = -H3'): H3' (p1 - p0) + H1' d0 + H2' d1.
fn hermite_d1(dw: vec4<f32>, dp: vec4<f32>, d0: vec4<f32>, d1: vec4<f32>) -> vec4<f32> {
    return dw.w * dp + dw.y * d0 + dw.z * d1;
}

fn store(sample: u32, value: vec4<f32>, derivative: vec4<f32>) {
    for (var c = 0u; c < DIM; c++) {
        points[sample * DIM + c] = value[c];
    }
    if DERIVATIVES {
        for (var c = 0u; c < DIM; c++) {
            derivatives[sample * DIM + c] = derivative[c];
        }
    }
}

// Stages segment `first_segment + i` of the tile; returns how many segments the tile has.
fn stage(first_segment: u32, i: u32) -> u32 {
    let count = min(TILE, params.segments - first_segment);
    if i < count {
        let g = first_segment + i;
        let entry = segments[g];
        let node = entry & ~LAST_SEGMENT;
        let stride = 2u * DIM + 1u;
        let base = node * stride;
        let h = nodes[base + 2u * DIM];
        tile_p0[i] = load(base);
        tile_d0[i] = h * load(base + DIM);
        tile_dp[i] = load(base + stride) - tile_p0[i];
        tile_d1[i] = h * load(base + stride + DIM);
        tile_inv_h[i] = 1.0 / h;
        // Every spline finished before this segment added one final sample.
        tile_first[i] = g * SAMPLES + (node - g);
    }
    return count;
}

@compute @workgroup_size(64)
fn eval(@builtin(workgroup_id) wg: vec3<u32>, @builtin(local_invocation_index) i: u32) {
    let first_segment = wg.x * TILE;
    let count = stage(first_segment, i);
    workgroupBarrier();
    for (var r = i; r < count * SAMPLES; r += TILE) {
        let l = r / SAMPLES;
        let j = r - l * SAMPLES;
        let w = table[2u * j];
        let value = hermite(w, tile_p0[l], tile_dp[l], tile_d0[l], tile_d1[l]);
        var derivative = vec4<f32>(0.0);
        if DERIVATIVES {
            let dw = table[2u * j + 1u];
            derivative = hermite_d1(dw, tile_dp[l], tile_d0[l], tile_d1[l]) * tile_inv_h[l];
        }
        store(tile_first[l] + j, value, derivative);
    }
    // The final knot (u = 1) of a spline whose last segment is here.
    if i < count && (segments[first_segment + i] & LAST_SEGMENT) != 0u {
        let w = table[2u * SAMPLES];
        let dw = table[2u * SAMPLES + 1u];
        let value = hermite(w, tile_p0[i], tile_dp[i], tile_d0[i], tile_d1[i]);
        let derivative = hermite_d1(dw, tile_dp[i], tile_d0[i], tile_d1[i]) * tile_inv_h[i];
        store(tile_first[i] + SAMPLES, value, derivative);
    }
}

// One invocation per segment, looping over its S samples: each invocation's stores are
// contiguous but neighbours write S samples apart. On a CPU adapter (lavapipe, whose
// SIMD lanes are the "invocations") this is the fastest shape; real GPUs want `eval`.
@compute @workgroup_size(64)
fn eval_lanes(@builtin(global_invocation_id) id: vec3<u32>) {
    let g = id.x;
    if g >= params.segments {
        return;
    }
    let entry = segments[g];
    let node = entry & ~LAST_SEGMENT;
    let stride = 2u * DIM + 1u;
    let base = node * stride;
    let h = nodes[base + 2u * DIM];
    let p0 = load(base);
    let d0 = h * load(base + DIM);
    let dp = load(base + stride) - p0;
    let d1 = h * load(base + stride + DIM);
    let inv_h = 1.0 / h;
    let first = g * SAMPLES + (node - g);
    // A trip count fixed at pipeline creation: the compiler may unroll it and fold the
    // bases at each u = j / S into constants. (A table load here would be a gather per lane.)
    for (var j = 0u; j < SAMPLES; j++) {
        let u = f32(j) * (1.0 / f32(SAMPLES));
        sample_lanes(first + j, u, p0, dp, d0, d1, inv_h);
    }
    if (entry & LAST_SEGMENT) != 0u {
        sample_lanes(first + SAMPLES, 1.0, p0, dp, d0, d1, inv_h);
    }
}

// One sample of `eval_lanes`.
fn sample_lanes(sample: u32, u: f32, p0: vec4<f32>, dp: vec4<f32>, d0: vec4<f32>, d1: vec4<f32>, inv_h: f32) {
    let w = bases(u);
    let value = hermite(w, p0, dp, d0, d1);
    var derivative = vec4<f32>(0.0);
    if DERIVATIVES {
        let dw = bases_d1(u);
        derivative = hermite_d1(dw, dp, d0, d1) * inv_h;
    }
    store(sample, value, derivative);
}

// The ceiling for `eval_lanes`: the same shape and stores, no loads or arithmetic.
@compute @workgroup_size(64)
fn store_only_lanes(@builtin(global_invocation_id) id: vec3<u32>) {
    let g = id.x;
    if g >= params.segments {
        return;
    }
    for (var j = 0u; j < SAMPLES; j++) {
        store(g * SAMPLES + j, vec4<f32>(f32(j)), vec4<f32>(0.0));
    }
}

// The ceiling `hermite bench` compares `eval` with: the same tiles and the same stores,
// with no control data loaded and no arithmetic.
@compute @workgroup_size(64)
fn store_only(@builtin(workgroup_id) wg: vec3<u32>, @builtin(local_invocation_index) i: u32) {
    let first_segment = wg.x * TILE;
    let count = min(TILE, params.segments - first_segment);
    let total = count * SAMPLES;
    let base = first_segment * SAMPLES;
    for (var r = i; r < total; r += TILE) {
        store(base + r, vec4<f32>(f32(r)), vec4<f32>(0.0));
    }
}
