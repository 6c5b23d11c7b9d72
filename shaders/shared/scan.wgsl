// An exclusive prefix sum over `data` (its first `n` values), in place, block by block:
// each workgroup scans SCAN_BLOCK values and writes their total to `sums`; the sums are
// scanned the same way (src/gpu/scan.rs records the levels), and `add_blocks` adds each
// block's scanned sum back to its values. Used on the per-segment counts of
// shaders/place.wgsl and on the per-tile counts of shaders/raster.wgsl.
const SCAN_THREADS: u32 = 256u;
const PER_THREAD: u32 = 4u;
const SCAN_BLOCK: u32 = 1024u;

struct ScanParams {
    n: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> scan: ScanParams;
@group(0) @binding(1) var<storage, read_write> data: array<u32>;
@group(0) @binding(2) var<storage, read_write> sums: array<u32>;

var<workgroup> partial: array<u32, SCAN_THREADS>;

@compute @workgroup_size(SCAN_THREADS)
fn scan_blocks(@builtin(workgroup_id) wg: vec3<u32>, @builtin(local_invocation_index) i: u32) {
    let base = wg.x * SCAN_BLOCK + i * PER_THREAD;
    var v: array<u32, PER_THREAD>;
    var own = 0u;
    for (var k = 0u; k < PER_THREAD; k++) {
        v[k] = 0u;
        if base + k < scan.n {
            v[k] = data[base + k];
        }
        own += v[k];
    }
    partial[i] = own;
    workgroupBarrier();
    // Hillis–Steele: after the step of offset o, partial[i] sums the 2o values up to i.
    for (var o = 1u; o < SCAN_THREADS; o = o * 2u) {
        var left = 0u;
        if i >= o {
            left = partial[i - o];
        }
        workgroupBarrier();
        partial[i] += left;
        workgroupBarrier();
    }
    var run = partial[i] - own;
    for (var k = 0u; k < PER_THREAD; k++) {
        if base + k < scan.n {
            data[base + k] = run;
        }
        run += v[k];
    }
    if i == SCAN_THREADS - 1u {
        sums[wg.x] = partial[i];
    }
}

@compute @workgroup_size(SCAN_THREADS)
fn add_blocks(@builtin(workgroup_id) wg: vec3<u32>, @builtin(local_invocation_index) i: u32) {
    let base = wg.x * SCAN_BLOCK + i * PER_THREAD;
    for (var k = 0u; k < PER_THREAD; k++) {
        if base + k < scan.n {
            data[base + k] += sums[wg.x];
        }
    }
}
