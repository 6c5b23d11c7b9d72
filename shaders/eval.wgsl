// Hermite evaluation of a chunk of segments: S samples per segment, plus the final knot
// of every spline whose last segment is in the chunk. The CPU twin is `fast` in src/cpu.rs.
//
// Each workgroup takes a tile of TILE consecutive segments. Phase 1: invocation i stages
// segment i's control data (p0, d0 = h m0, d1 = h m1, p1, 1/h, first sample) in workgroup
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
var<workgroup> tile_p1: array<vec4<f32>, TILE>;
var<workgroup> tile_inv_h: array<f32, TILE>;
var<workgroup> tile_first: array<u32, TILE>;

fn load(at: u32) -> vec4<f32> {
    var v = vec4<f32>(0.0);
    for (var c = 0u; c < DIM; c++) {
        v[c] = nodes[at + c];
    }
    return v;
}

// (H0, H1, H2, H3)(u), as `bases` in src/basis.rs.
fn bases(u: f32) -> vec4<f32> {
    let u2 = u * u;
    let u3 = u2 * u;
    return vec4<f32>(1.0 - 3.0 * u2 + 2.0 * u3, u - 2.0 * u2 + u3, u3 - u2, 3.0 * u2 - 2.0 * u3);
}

// Their derivatives, as `bases_d1` in src/basis.rs.
fn bases_d1(u: f32) -> vec4<f32> {
    let u2 = u * u;
    return vec4<f32>(6.0 * u2 - 6.0 * u, 1.0 - 4.0 * u + 3.0 * u2, 3.0 * u2 - 2.0 * u, 6.0 * u - 6.0 * u2);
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
        tile_p1[i] = load(base + stride);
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
        let value = w.x * tile_p0[l] + w.y * tile_d0[l] + w.z * tile_d1[l] + w.w * tile_p1[l];
        var derivative = vec4<f32>(0.0);
        if DERIVATIVES {
            let dw = table[2u * j + 1u];
            derivative = (dw.x * tile_p0[l] + dw.y * tile_d0[l] + dw.z * tile_d1[l] + dw.w * tile_p1[l]) * tile_inv_h[l];
        }
        store(tile_first[l] + j, value, derivative);
    }
    // The final knot (u = 1) of a spline whose last segment is here.
    if i < count && (segments[first_segment + i] & LAST_SEGMENT) != 0u {
        let w = table[2u * SAMPLES];
        let dw = table[2u * SAMPLES + 1u];
        let value = w.x * tile_p0[i] + w.y * tile_d0[i] + w.z * tile_d1[i] + w.w * tile_p1[i];
        let derivative = (dw.x * tile_p0[i] + dw.y * tile_d0[i] + dw.z * tile_d1[i] + dw.w * tile_p1[i]) * tile_inv_h[i];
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
    let p1 = load(base + stride);
    let d1 = h * load(base + stride + DIM);
    let inv_h = 1.0 / h;
    let first = g * SAMPLES + (node - g);
    let count = SAMPLES + select(0u, 1u, (entry & LAST_SEGMENT) != 0u);
    for (var j = 0u; j < count; j++) {
        // The bases are computed, not loaded: a table load here is a gather per lane.
        let u = f32(j) * (1.0 / f32(SAMPLES));
        let w = bases(u);
        let value = w.x * p0 + w.y * d0 + w.z * d1 + w.w * p1;
        var derivative = vec4<f32>(0.0);
        if DERIVATIVES {
            let dw = bases_d1(u);
            derivative = (dw.x * p0 + dw.y * d0 + dw.z * d1 + dw.w * p1) * inv_h;
        }
        store(first + j, value, derivative);
    }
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
