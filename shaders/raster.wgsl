// Strokes drawn by a compute rasteriser, in two steps as Vello's coarse and fine passes:
// the polyline's pieces (samples i and i + 1 of one spline) are binned into 64-pixel
// tiles, each tile's list in the pieces' order (`bin_count`, a prefix sum, `tile_starts`,
// `bin_scatter`), then every pixel walks its tile's list from the last piece to the
// first, compositing front to back, and stops once it is opaque (`raster`). A batch of
// 100 000 splines covers each pixel about a thousand times, and the few strokes in front
// decide its colour: a pixel stops after them, where triangles blended back to front
// (the GPU's own way, shaders/render.wgsl) pay for all. src/gpu/render/tiles.rs runs the passes,
// chunk by chunk from the batch's end, and puts the result on the caller's target.
//
// A spline's stroke is the union of its pieces' capsules (round caps and joins, as
// tiny-skia's round-joined strokes): a spline's pieces in a tile's list are consecutive,
// so a pixel takes the nearest of them and composites the spline once, by the coverage of
// a one-pixel box filter at that distance.

// The side of a tile, in pixels (twin of `TILE_PX` in src/gpu/render/tiles.rs).
const TILE: u32 = 64u;
// Most list entries one invocation of `raster` may walk (`SLICE` in src/gpu/render/tiles.rs,
// which passes the slice it uses as `slice_len`): llvmpipe ends an invocation's loops after
// 65 535 iterations, about 279 a batch of 256 entries here, so a longer list takes several
// dispatches.

// The top bits of a sample's span word: the last and the first sample of its spline. The
// other bits are the spline's index.
const LAST: u32 = 0x80000000u;
const FIRST: u32 = 0x40000000u;
const NONE: u32 = 0xffffffffu;
// Past this opacity nothing behind a pixel can change its 8-bit value (1 - 1/1024).
const OPAQUE: f32 = 0.9990234;

struct Params {
    look: ViewStyle,
    dim: u32,
    // Where the `points` and `spans` bindings start, in their own elements.
    points_base: u32,
    spans_base: u32,
    // This chunk's pieces: `first + j` for j < `pieces` (a piece is its first sample).
    first: u32,
    pieces: u32,
    // Pieces per invocation of the bin passes, and their number.
    block: u32,
    blocks: u32,
    // The band's tile grid, its first pixel row, its width and height in pixels.
    tiles_x: u32,
    tiles_y: u32,
    band: u32,
    width: u32,
    rows: u32,
    // Which slice of `slice_len` entries of each tile's list `raster` walks, counted from
    // the end.
    slice: u32,
    slice_len: u32,
    // Loop iterations a bin invocation may start a piece within (see `walk`).
    budget: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> points: array<f32>;
@group(0) @binding(2) var<storage, read> spans: array<u32>;
// Per tile and block (tile-major), the pieces the block puts in the tile; scanned, where
// the block's entries of the tile start.
@group(0) @binding(3) var<storage, read_write> counts: array<u32>;
// The tiles' lists, one after another, in order: entries of a kept piece's slot and the
// blocks of the tile it meets (see `blocks_met`).
@group(0) @binding(4) var<storage, read_write> lists: array<u32>;
// Per pixel of the band, premultiplied colour and opacity composited so far.
@group(0) @binding(5) var<storage, read_write> accum: array<vec4<f32>>;
// Where each tile's list starts, then their total, then the flag of a bin invocation
// that ran past its budget; from `opaque_at()`, whether each tile's pixels are all opaque
// (the bin passes skip it, so that the chunks behind the first cost little but their
// count), then whether each 16 x 16 block's are, as `raster` left them (`tile_flags`
// gathers them).
@group(0) @binding(6) var<storage, read_write> state: array<u32>;
// The chunk's pieces that went into some tile, in the band's pixels (a, b), and their
// splines, written by `bin_count` compacted to the front of each block's slots (owner
// NONE after a block's last kept piece).
@group(0) @binding(7) var<storage, read_write> pieces: array<vec4<f32>>;
@group(0) @binding(8) var<storage, read_write> owners: array<u32>;

// Where the tiles' opacity starts in `state`.
fn opaque_at() -> u32 {
    return params.tiles_x * params.tiles_y + 2u;
}

// Sample i in the band's pixels: x and y of dims 2 to 4; for dim 1 the graph (t, x), t
// beside each span word.
fn sample_px(i: u32) -> vec2<f32> {
    var p: vec2<f32>;
    if params.dim == 1u {
        p = vec2<f32>(bitcast<f32>(spans[2u * i - params.spans_base]), points[i - params.points_base]);
    } else {
        let o = i * params.dim - params.points_base;
        p = vec2<f32>(points[o], points[o + 1u]);
    }
    return (p - params.look.centre) * params.look.scale + params.look.half - vec2<f32>(0.0, f32(params.band));
}

fn span_of(i: u32) -> u32 {
    if params.dim == 1u {
        return spans[2u * i + 1u - params.spans_base];
    }
    return spans[i - params.spans_base];
}

// The tile index of pixel coordinate v on an axis of n tiles, clamped to -1..n.
fn tile_of(v: f32, n: u32) -> i32 {
    return i32(clamp(floor(v / f32(TILE)), -1.0, f32(n)));
}

// A list entry: the piece's chunk-local index in its low INDEX_BITS bits (a chunk holds at
// most 2^INDEX_BITS pieces, `MOST_PIECES` in src/gpu/render/tiles.rs), and above them the
// 16 x 16 blocks of the tile its box widened by the reach meets, as x0, x1, y0, y1 two
// bits each (x0 > x1 where it meets none), so that `raster` loads only the pieces that
// meet its block.
const INDEX_BITS: u32 = 23u;
const INDEX: u32 = 0x7fffffu;
const PER: i32 = i32(TILE / 16u);

fn blocks_met(q: vec4<f32>, c: i32, r: i32) -> u32 {
    let reach = params.look.radius + 0.515;
    let lo = (min(q.xy, q.zw) - reach) / 16.0 - vec2<f32>(f32(c * PER), f32(r * PER));
    let hi = (max(q.xy, q.zw) + reach) / 16.0 - vec2<f32>(f32(c * PER), f32(r * PER));
    if any(hi < vec2<f32>(0.0)) || any(vec2<f32>(f32(PER)) <= lo) {
        return 3u;
    }
    let a = vec2<u32>(clamp(floor(lo), vec2<f32>(0.0), vec2<f32>(f32(PER - 1))));
    let b = vec2<u32>(clamp(floor(hi), vec2<f32>(0.0), vec2<f32>(f32(PER - 1))));
    return a.x | (b.x << 2u) | (a.y << 4u) | (b.y << 6u);
}

// Block g's pieces, in order, into every tile their capsule (widened to the filter's reach)
// may touch: per row of tiles, the columns of the piece's part within the row, widened.
// Counts them, putting each piece that goes into a tile in pixels in `pieces` and its
// spline in `owners`, compacted to the front of the block's slots (NONE after the last,
// where the block has fewer), or (`scatter`) walks those and writes them at the scanned
// positions: pieces on opaque tiles, most of a dense batch's behind its front chunk, are
// then passed over once, in the count. A piece takes at most 1 + rows + tiles steps,
// which src/gpu/render/tiles.rs bounds; a block is begun at a size that fits most batches, and
// a piece begun past `budget` iterations stops the count and raises the flag after the
// tile starts, so that the host counts the chunk again in blocks sized for the worst
// case (the scatter walks as the count did, over fewer pieces).
fn walk(g: u32, scatter: bool) {
    let lo = g * params.block;
    let hi = min(lo + params.block, params.pieces);
    let reach = params.look.radius + 0.515;
    // One loop, each iteration one step: a piece begun, a row of tiles begun, or a tile.
    // (llvmpipe counts a vector of invocations' iterations; nested loops would count the
    // most rows of any lane times the most tiles of any, one flat loop only the most
    // steps of any lane, which `work` bounds.)
    var work = 0u;
    // The count's next piece of the chunk (`j`), and the slot of the piece begun (`m`):
    // the count keeps a piece's slot once it has gone into a tile; the scatter walks the
    // slots.
    var j = lo;
    var m = lo;
    var q = vec4<f32>(0.0);
    var r = 0;
    var r1 = -1;
    var c = 0;
    var c1 = -1;
    // A piece begun and not yet finished, and whether it went into a tile.
    var open = false;
    var binned = false;
    loop {
        work += 1u;
        if c <= c1 {
            binned = bin(g, c, r, m, q, scatter) || binned;
            c += 1;
            continue;
        }
        if r < r1 {
            // The next row: the columns of the piece's part within its rows of pixels,
            // widened by the reach.
            r += 1;
            let d = q.zw - q.xy;
            var t0 = 0.0;
            var t1 = 1.0;
            if abs(d.y) > 1e-6 {
                let ta = (f32(r * i32(TILE)) - reach - q.y) / d.y;
                let tb = (f32((r + 1) * i32(TILE)) + reach - q.y) / d.y;
                t0 = clamp(min(ta, tb), 0.0, 1.0);
                t1 = clamp(max(ta, tb), 0.0, 1.0);
            }
            let xa = q.x + d.x * t0;
            let xb = q.x + d.x * t1;
            c = max(tile_of(min(xa, xb) - reach, params.tiles_x), 0);
            c1 = min(tile_of(max(xa, xb) + reach, params.tiles_x), i32(params.tiles_x) - 1);
            continue;
        }
        if open {
            if binned {
                m += 1u;
            }
            open = false;
        }
        if j >= hi || (scatter && owners[j] == NONE) {
            if !scatter && m < hi {
                owners[m] = NONE;
            }
            break;
        }
        if work > params.budget {
            state[params.tiles_x * params.tiles_y + 1u] = 1u;
            break;
        }
        // The next piece: its rows of tiles.
        c1 = -1;
        r1 = -1;
        if scatter {
            m = j;
            q = pieces[j];
            j += 1u;
        } else {
            let i = params.first + j;
            j += 1u;
            let span = span_of(i);
            if (span & LAST) != 0u {
                continue;
            }
            q = vec4<f32>(sample_px(i), sample_px(i + 1u));
            pieces[m] = q;
            owners[m] = span & ~FIRST;
        }
        open = true;
        binned = false;
        let x0 = max(tile_of(min(q.x, q.z) - reach, params.tiles_x), 0);
        let x1 = min(tile_of(max(q.x, q.z) + reach, params.tiles_x), i32(params.tiles_x) - 1);
        let y0 = max(tile_of(min(q.y, q.w) - reach, params.tiles_y), 0);
        let y1 = min(tile_of(max(q.y, q.w) + reach, params.tiles_y), i32(params.tiles_y) - 1);
        if x1 - x0 <= 1 && y1 - y0 <= 1 {
            // Most pieces: a box within 2 x 2 tiles, binned into each in this one step
            // (one more, on a diagonal, than the rows would give; `raster` skips it).
            if x0 <= x1 && y0 <= y1 {
                binned = bin(g, x0, y0, m, q, scatter);
                if x1 > x0 {
                    binned = bin(g, x1, y0, m, q, scatter) || binned;
                }
                if y1 > y0 {
                    binned = bin(g, x0, y1, m, q, scatter) || binned;
                    if x1 > x0 {
                        binned = bin(g, x1, y1, m, q, scatter) || binned;
                    }
                }
            }
            continue;
        }
        r = y0 - 1;
        r1 = y1;
    }
}

// Piece j (`q`) of block g into tile (c, r) unless its blocks are all opaque: counted, or
// (`scatter`) written at the block's next position in the tile's list. Whether it was.
fn bin(g: u32, c: i32, r: i32, j: u32, q: vec4<f32>, scatter: bool) -> bool {
    let tile = u32(r) * params.tiles_x + u32(c);
    if state[opaque_at() + tile] != 0u {
        return false;
    }
    let k = tile * params.blocks + g;
    if scatter {
        let at = counts[k];
        lists[at] = j | (blocks_met(q, c, r) << INDEX_BITS);
        counts[k] = at + 1u;
    } else {
        counts[k] += 1u;
    }
    return true;
}

@compute @workgroup_size(64)
fn bin_count(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x < params.blocks {
        walk(id.x, false);
    }
}

@compute @workgroup_size(64)
fn bin_scatter(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x < params.blocks {
        walk(id.x, true);
    }
}

// After the scan: each tile's first entry, and the total after the last tile.
@compute @workgroup_size(64)
fn tile_starts(@builtin(global_invocation_id) id: vec3<u32>) {
    let tiles = params.tiles_x * params.tiles_y;
    if id.x <= tiles {
        state[id.x] = counts[id.x * params.blocks];
    }
}

// After `raster`: a tile is opaque when its blocks all are.
@compute @workgroup_size(64)
fn tile_flags(@builtin(global_invocation_id) id: vec3<u32>) {
    let tiles = params.tiles_x * params.tiles_y;
    if id.x >= tiles {
        return;
    }
    let per = TILE / 16u;
    let blocks_x = (params.width + 15u) / 16u;
    let blocks_y = (params.rows + 15u) / 16u;
    let bx = (id.x % params.tiles_x) * per;
    let by = (id.x / params.tiles_x) * per;
    var all = 1u;
    for (var y = by; y < min(by + per, blocks_y); y++) {
        for (var x = bx; x < min(bx + per, blocks_x); x++) {
            all &= state[opaque_at() + tiles + y * blocks_x + x];
        }
    }
    state[opaque_at() + id.x] = all;
}

// Four pixels' colour, structure of arrays: premultiplied red, green, blue and opacity.
struct Quad {
    r: vec4<f32>,
    g: vec4<f32>,
    b: vec4<f32>,
    a: vec4<f32>,
}

// The spline's coverage at squared distances `d2` from four pixels' centres, composited
// under `acc` (nothing where a pixel is already opaque).
fn composite(acc: Quad, spline: u32, d2: vec4<f32>) -> Quad {
    if spline == NONE {
        return acc;
    }
    // The band [-radius, radius] across, filtered by a one-pixel box: the overlap of
    // [d - 1/2, d + 1/2] with it.
    let d = sqrt(d2);
    let r = params.look.radius;
    let cover = clamp(min(vec4<f32>(r), d + 0.5) - max(vec4<f32>(-r), d - 0.5), vec4<f32>(0.0), vec4<f32>(1.0));
    if all(cover <= vec4<f32>(0.0)) {
        return acc;
    }
    let colour = palette_colour(spline, params.look.palette, params.look.solid);
    let a = select(colour.a * cover * (1.0 - acc.a), vec4<f32>(0.0), acc.a >= vec4<f32>(OPAQUE));
    return Quad(acc.r + colour.r * a, acc.g + colour.g * a, acc.b + colour.b * a, acc.a + a);
}

// The squared distances from four points (xs, ys) to the segment [q.xy, q.zw].
fn to_segment2(xs: vec4<f32>, ys: vec4<f32>, q: vec4<f32>) -> vec4<f32> {
    let ab = q.zw - q.xy;
    let l2 = dot(ab, ab);
    let px = xs - q.x;
    let py = ys - q.y;
    var t = vec4<f32>(0.0);
    if l2 > 0.0 {
        t = clamp((px * ab.x + py * ab.y) / l2, vec4<f32>(0.0), vec4<f32>(1.0));
    }
    let ex = px - ab.x * t;
    let ey = py - ab.y * t;
    return ex * ex + ey * ey;
}

// A workgroup draws a 16 x 16 block of its tile's pixels, an invocation a 2 x 2 quad of
// them. It walks the tile's list from the end in batches of STAGE entries: the
// invocations stage them in workgroup memory, setting each one's bit in the batch's mask
// if its box (widened by the filter's reach) meets the block; then every quad with a
// pixel still open composites the masked entries back to front. The walk stops when the
// list's slice is done or every pixel is opaque, so a block covered by the strokes in
// front reads nothing behind them, and one no stroke reaches reads each entry once, not
// once per pixel. Software adapters pay most for invocations and barriers, hence quads
// and one barrier a batch (a uniform load): entries go to two buffers and masks to three
// in turn, so that a batch is staged while quads may still walk the one before, and a
// mask is cleared two batches ahead of its use.
const STAGE: u32 = 256u;
const QUADS: u32 = 64u;
var<workgroup> staged: array<array<vec4<f32>, STAGE>, 2>;
var<workgroup> staged_owner: array<array<u32, STAGE>, 2>;
var<workgroup> masks: array<array<atomic<u32>, 8>, 3>;
var<workgroup> open: atomic<u32>;
var<workgroup> shared_range: vec2<u32>;
var<workgroup> shared_open: u32;

@compute @workgroup_size(8, 8)
fn raster(
    @builtin(local_invocation_id) lid: vec3<u32>,
    @builtin(workgroup_id) wg: vec3<u32>,
    @builtin(local_invocation_index) li: u32,
) {
    // The quad's pixels: (x, y), (x + 1, y), (x, y + 1), (x + 1, y + 1).
    let x = wg.x * 16u + lid.x * 2u;
    let y = wg.y * 16u + lid.y * 2u;
    let xs = vec4<u32>(x, x + 1u, x, x + 1u);
    let ys = vec4<u32>(y, y, y + 1u, y + 1u);
    let inside = (xs < vec4<u32>(params.width)) & (ys < vec4<u32>(params.rows));
    let at = ys * params.width + xs;
    var acc = Quad(vec4<f32>(0.0), vec4<f32>(0.0), vec4<f32>(0.0), vec4<f32>(1.0));
    for (var c = 0u; c < 4u; c++) {
        if inside[c] {
            let v = accum[at[c]];
            acc.r[c] = v.r;
            acc.g[c] = v.g;
            acc.b[c] = v.b;
            acc.a[c] = v.a;
        }
    }
    var live = any(acc.a < vec4<f32>(OPAQUE));
    if li == 0u {
        atomicStore(&open, 0u);
        let tile = (wg.y * 16u / TILE) * params.tiles_x + wg.x * 16u / TILE;
        let start = state[tile];
        let skip = params.slice * params.slice_len;
        let stop = max(state[tile + 1u], start + skip) - skip;
        shared_range = vec2<u32>(max(start, stop - min(stop, params.slice_len)), stop);
    }
    if li < 24u {
        atomicStore(&masks[li / 8u][li % 8u], 0u);
    }
    workgroupBarrier();
    if live {
        atomicAdd(&open, 1u);
    }
    let range = workgroupUniformLoad(&shared_range);

    let lo = range.x;
    var k = range.y;
    // The block within its tile.
    let here = wg.xy % u32(PER);
    let px = vec4<f32>(xs) + 0.5;
    let py = vec4<f32>(ys) + 0.5;
    var spline = NONE;
    var near = vec4<f32>(3.4e38);
    var batch = 0u;
    loop {
        if k <= lo {
            break;
        }
        let n = min(STAGE, k - lo);
        let base = k - n;
        let buf = batch % 2u;
        let mask = batch % 3u;
        // (Read while quads may still be closing: a stale count only costs a batch.)
        if li == 0u {
            shared_open = atomicLoad(&open);
        }
        if li < 8u {
            atomicStore(&masks[(batch + 1u) % 3u][li], 0u);
        }
        for (var e = li; e < n; e += QUADS) {
            let word = lists[base + e];
            let met = word >> INDEX_BITS;
            let x0 = met & 3u;
            let x1 = (met >> 2u) & 3u;
            let y0 = (met >> 4u) & 3u;
            let y1 = met >> 6u;
            if x0 <= here.x && here.x <= x1 && y0 <= here.y && here.y <= y1 {
                let j = word & INDEX;
                staged[buf][e] = pieces[j];
                staged_owner[buf][e] = owners[j];
                atomicOr(&masks[mask][e / 32u], 1u << (e % 32u));
            }
        }
        if workgroupUniformLoad(&shared_open) == 0u {
            break;
        }
        if live {
            for (var w = 8u; w > 0u; w--) {
                var bits = atomicLoad(&masks[mask][w - 1u]);
                while bits != 0u {
                    let bit = 31u - countLeadingZeros(bits);
                    bits ^= 1u << bit;
                    let e = (w - 1u) * 32u + bit;
                    let s = staged_owner[buf][e];
                    if s != spline {
                        acc = composite(acc, spline, near);
                        if all(acc.a >= vec4<f32>(OPAQUE)) {
                            live = false;
                            spline = NONE;
                            atomicSub(&open, 1u);
                            break;
                        }
                        spline = s;
                        near = vec4<f32>(3.4e38);
                    }
                    near = min(near, to_segment2(px, py, staged[buf][e]));
                }
                if !live {
                    break;
                }
            }
        }
        k = base;
        batch += 1u;
    }
    acc = composite(acc, spline, near);
    if live && all(acc.a >= vec4<f32>(OPAQUE)) {
        atomicSub(&open, 1u);
    }
    workgroupBarrier();
    if li == 0u {
        let blocks_x = (params.width + 15u) / 16u;
        let at = params.tiles_x * params.tiles_y + wg.y * blocks_x + wg.x;
        state[opaque_at() + at] = select(0u, 1u, atomicLoad(&open) == 0u);
    }
    for (var c = 0u; c < 4u; c++) {
        if inside[c] {
            accum[at[c]] = vec4<f32>(acc.r[c], acc.g[c], acc.b[c], acc.a[c]);
        }
    }
}
