//! The CPU renderer: the twin of the GPU's tile rasteriser (`shaders/raster.wgsl`, then
//! `shaders/resolve.wgsl`), drawing the same picture from the same samples without a GPU,
//! on all cores.
//!
//! The samples are [`crate::cpu::evaluate`]'s (within [`TOLERANCE_PX`](super::TOLERANCE_PX)
//! of the curve unless the picture asks otherwise), mapped to pixels in f32 as the shaders
//! map them. The polyline's pieces (samples i and i + 1 of one spline) are binned in order
//! into 64-pixel tiles, in chunks from the batch's end; each tile walks its list from the
//! last piece to the first, takes per pixel the nearest of a spline's consecutive pieces,
//! and composites that spline once by the coverage of a one-pixel box filter at that
//! distance, front to back, until the pixel is opaque; tiles all opaque take no more
//! pieces. The result is put on white as the resolve pass blends it. Tiles go to rayon's
//! threads; a picture too large to hold its composited pixels at once goes in bands of
//! rows.

use rayon::prelude::*;

use super::{Image, Picture, Style, View, sampling_for, view_of};
use crate::curves::Curves;
use crate::error::{Error, Result};
use crate::memory::ensure_fits;
use crate::samples::Samples;
use crate::sampling::Derivatives;

/// The largest side of a picture the CPU renderer draws, in pixels (what GPUs commonly
/// allow for a texture's side, `max_texture_dimension_2d`).
pub const MAX_SIDE: u32 = 16_384;

/// The side of a tile, in pixels (`TILE` in `shaders/raster.wgsl`).
const TILE: usize = 64;

/// Pixels in a tile.
const TILE_AREA: usize = TILE * TILE;

/// Past this opacity nothing behind a pixel can change its 8-bit value (1 - 1/1024), as in
/// the shader.
const OPAQUE: f32 = 0.999_023_4;

/// About how many pieces one chunk bins before its tiles composite them.
const CHUNK: usize = 1 << 20;

/// The most composited pixels (16 bytes each) one band of rows holds: 64 MiB.
const BAND_PIXELS: usize = 1 << 22;

/// No spline (`NONE` in the shader).
const NONE: u32 = u32::MAX;

/// Refuses a picture side of 0 or past [`MAX_SIDE`], and a picture that memory cannot
/// hold (its pixels and one band of composited pixels), before anything is allocated.
pub fn check_size(size: [u32; 2]) -> Result<()> {
    if size.iter().any(|&s| s == 0 || s > MAX_SIDE) {
        return Err(Error::Invalid(format!(
            "picture size {}x{}: each side must be 1 to {MAX_SIDE} pixels on the CPU",
            size[0], size[1]
        )));
    }
    let (w, h) = (size[0] as usize, size[1] as usize);
    let band = band_tiles(w, h, BAND_PIXELS) * TILE * w.next_multiple_of(TILE);
    ensure_fits(
        &format!("a {w}x{h} picture"),
        (w * h * 4 + band * 16) as u128,
    )
}

/// Draws `curves` as `picture` says, on a white background, on the CPU: sampled by
/// [`crate::cpu::evaluate`] (within a quarter pixel unless the picture asks otherwise),
/// then [`draw`]n. [`Picture::method`] does not apply: the picture is the tile
/// rasteriser's.
pub fn render(curves: &Curves, picture: &Picture) -> Result<Image> {
    check_size(picture.size)?;
    let view = view_of(curves, picture.size);
    let sampling = picture
        .sampling
        .clone()
        .unwrap_or_else(|| sampling_for(&view));
    sampling.validate()?;
    let samples = crate::cpu::evaluate(curves, &sampling, Derivatives::None)?;
    draw(curves, samples, &view, &picture.style)
}

/// Draws `samples` (of `curves`, positions of any sampling) as strokes on white, mapped
/// by `view` and stroked as `style` says; 1-D splines are drawn as the graph (t, x).
pub fn draw(curves: &Curves, samples: Samples, view: &View, style: &Style) -> Result<Image> {
    draw_in_parts(curves, samples, view, style, CHUNK, BAND_PIXELS)
}

/// [`draw`] with chunks of about `chunk` pieces and bands of at most `band_pixels`
/// composited pixels (at least a row of tiles), so that small pictures take several of
/// each: for tests. The picture is the same whatever they are.
#[doc(hidden)]
pub fn draw_in_parts(
    curves: &Curves,
    samples: Samples,
    view: &View,
    style: &Style,
    chunk: usize,
    band_pixels: usize,
) -> Result<Image> {
    check_size(view.size)?;
    samples.layout.check_matches(curves)?;
    let offsets = samples.layout.offsets.clone();
    let px = pixels(curves, samples, view);
    let [w, h] = view.size.map(|s| s as usize);
    let raster = Raster {
        px: &px,
        offsets: &offsets,
        style,
        radius: 0.5 * style.line_width,
        width: w,
        height: h,
        tiles_x: w.div_ceil(TILE),
        chunk: chunk.max(1),
    };
    let mut rgba = vec![0u8; w * h * 4];
    let band = band_tiles(w, h, band_pixels);
    for (b, rows) in rgba.chunks_mut(band * TILE * w * 4).enumerate() {
        raster.band(b * band, rows);
    }
    Ok(Image {
        width: view.size[0],
        height: view.size[1],
        rgba,
    })
}

/// Rows of tiles in one band of at most `most` pixels (but one row).
fn band_tiles(w: usize, h: usize, most: usize) -> usize {
    (most / (w.next_multiple_of(TILE) * TILE)).clamp(1, h.div_ceil(TILE))
}

/// Every sample's pixel position, x and y interleaved, in f32 as the shaders form it:
/// `(p - centre) * scale + half`, y down; for dim 1 the graph (t, x). Dim 2's positions
/// are mapped where they lie.
fn pixels(curves: &Curves, samples: Samples, view: &View) -> Vec<f32> {
    let centre = view.centre.map(|c| c as f32);
    let scale = [view.scale as f32, -view.scale as f32];
    let half = view.size.map(|s| 0.5 * s as f32);
    let map = |p: &mut [f32]| {
        p[0] = (p[0] - centre[0]) * scale[0] + half[0];
        p[1] = (p[1] - centre[1]) * scale[1] + half[1];
    };
    let layout = &samples.layout;
    let mut px = match layout.dim {
        2 => samples.points,
        1 => {
            let mut px = Vec::with_capacity(2 * layout.len());
            for s in 0..layout.splines() {
                let x = &samples.points[layout.spline(s)];
                for ((_, t), &x) in layout.parameters(curves, s).zip(x) {
                    px.extend([t as f32, x]);
                }
            }
            px
        }
        dim => samples
            .points
            .chunks_exact(dim)
            .flat_map(|p| [p[0], p[1]])
            .collect(),
    };
    px.par_chunks_mut(2 << 12)
        .for_each(|c| c.chunks_exact_mut(2).for_each(map));
    px
}

/// One piece of a tile's list: its two ends in pixels and its spline.
#[derive(Debug, Clone, Copy)]
struct Entry {
    a: [f32; 2],
    b: [f32; 2],
    spline: u32,
}

/// What every band, chunk and tile of one [`draw`] shares.
struct Raster<'a> {
    /// Pixel positions, x and y per sample.
    px: &'a [f32],
    /// Where each spline's samples start, and the total.
    offsets: &'a [usize],
    style: &'a Style,
    /// Half the line width.
    radius: f32,
    width: usize,
    height: usize,
    tiles_x: usize,
    /// About how many pieces a chunk bins.
    chunk: usize,
}

impl Raster<'_> {
    /// Draws the rows of tile rows `first..` that `rgba` holds (whole rows of pixels).
    fn band(&self, first: usize, rgba: &mut [u8]) {
        let rows = rgba.len() / (4 * self.width);
        let tiles_y = rows.div_ceil(TILE);
        let tiles = self.tiles_x * tiles_y;
        let mut accum = vec![[0f32; 4]; tiles * TILE_AREA];
        let mut opaque = vec![false; tiles];
        let splines = self.offsets.len() - 1;
        let threads = rayon::current_num_threads();
        let mut bins: Vec<Vec<Vec<Entry>>> = Vec::new();
        // Chunks of splines from the batch's end, each cut into parts binned side by side.
        let mut end = splines;
        while end > 0 && opaque.iter().any(|o| !o) {
            let mut start = end;
            while start > 0 && self.offsets[end] - self.offsets[start] < self.chunk {
                start -= 1;
            }
            let parts = split(self.offsets, start..end, 4 * threads);
            bins.resize_with(parts.len(), Vec::new);
            bins.par_iter_mut().zip(&parts).for_each(|(lists, part)| {
                lists.resize_with(tiles, Vec::new);
                lists.iter_mut().for_each(Vec::clear);
                self.bin(part.clone(), first, tiles_y, &opaque, lists);
            });
            let bins = &bins[..parts.len()];
            accum
                .par_chunks_mut(TILE_AREA)
                .zip(opaque.par_iter_mut())
                .enumerate()
                .filter(|(_, (_, o))| !**o)
                .for_each(|(k, (acc, o))| {
                    let (tx, ty) = (k % self.tiles_x, k / self.tiles_x);
                    *o = self.tile([tx * TILE, (first + ty) * TILE], acc, bins, k);
                });
            end = start;
        }
        // On white, as the resolve pass's premultiplied blend puts it: rgb + (1 - a).
        let width = self.width;
        rgba.par_chunks_mut(4 * width)
            .enumerate()
            .for_each(|(y, row)| {
                let (ty, iy) = (y / TILE, y % TILE);
                for (x, p) in row.chunks_exact_mut(4).enumerate() {
                    let k = ty * self.tiles_x + x / TILE;
                    let c = accum[k * TILE_AREA + iy * TILE + x % TILE];
                    let unorm = |v: f32| ((v + 1.0 - c[3]).clamp(0.0, 1.0) * 255.0 + 0.5) as u8;
                    p.copy_from_slice(&[unorm(c[0]), unorm(c[1]), unorm(c[2]), 255]);
                }
            });
    }

    /// Splines `splines`' pieces, in order, into every tile of the band (tile rows
    /// `first..first + tiles_y`) their capsule widened by the filter's reach may touch, but
    /// tiles already opaque: per row of tiles, the columns of the piece's part within it.
    fn bin(
        &self,
        splines: std::ops::Range<usize>,
        first: usize,
        tiles_y: usize,
        opaque: &[bool],
        lists: &mut [Vec<Entry>],
    ) {
        let reach = self.radius + 0.515;
        let tile = TILE as f32;
        let (nx, ny) = (self.tiles_x as i64, tiles_y as i64);
        let top = (first * TILE) as f32;
        let of = |v: f32, n: i64| ((v / tile).floor().clamp(-1.0, n as f32)) as i64;
        let mut put = |c: i64, r: i64, e: Entry| {
            let k = (r * nx + c) as usize;
            if !opaque[k] {
                lists[k].push(e);
            }
        };
        for s in splines {
            let (lo, hi) = (self.offsets[s], self.offsets[s + 1]);
            for i in lo..hi.saturating_sub(1) {
                let a = [self.px[2 * i], self.px[2 * i + 1]];
                let b = [self.px[2 * i + 2], self.px[2 * i + 3]];
                let e = Entry {
                    a,
                    b,
                    spline: s as u32,
                };
                let (ya, yb) = (a[1] - top, b[1] - top);
                let x0 = of(a[0].min(b[0]) - reach, nx).max(0);
                let x1 = of(a[0].max(b[0]) + reach, nx).min(nx - 1);
                let y0 = of(ya.min(yb) - reach, ny).max(0);
                let y1 = of(ya.max(yb) + reach, ny).min(ny - 1);
                if x0 > x1 || y0 > y1 {
                    continue;
                }
                if x1 - x0 <= 1 && y1 - y0 <= 1 {
                    for r in y0..=y1 {
                        for c in x0..=x1 {
                            put(c, r, e);
                        }
                    }
                    continue;
                }
                // The columns of the piece's part within each row of tiles, widened.
                let d = [b[0] - a[0], yb - ya];
                for r in y0..=y1 {
                    let (mut t0, mut t1) = (0f32, 1f32);
                    if d[1].abs() > 1e-6 {
                        let ta = ((r as f32) * tile - reach - ya) / d[1];
                        let tb = ((r + 1) as f32 * tile + reach - ya) / d[1];
                        t0 = ta.min(tb).clamp(0.0, 1.0);
                        t1 = ta.max(tb).clamp(0.0, 1.0);
                    }
                    let (xa, xb) = (a[0] + d[0] * t0, a[0] + d[0] * t1);
                    let c0 = of(xa.min(xb) - reach, nx).max(0);
                    let c1 = of(xa.max(xb) + reach, nx).min(nx - 1);
                    for c in c0..=c1 {
                        put(c, r, e);
                    }
                }
            }
        }
    }

    /// Tile `k` (its first pixel at `origin`) composites its lists in `bins` (parts in
    /// order) from the last piece to the first into `acc`, until every pixel is opaque:
    /// whether they all are.
    fn tile(
        &self,
        origin: [usize; 2],
        acc: &mut [[f32; 4]],
        bins: &[Vec<Vec<Entry>>],
        k: usize,
    ) -> bool {
        let w = TILE.min(self.width - origin[0]);
        let h = TILE.min(self.height - origin[1]);
        let inside = |i: usize| i % TILE < w && i / TILE < h;
        let mut open = (0..TILE_AREA)
            .filter(|&i| inside(i) && acc[i][3] < OPAQUE)
            .count();
        if open == 0 {
            return true;
        }
        let r = self.radius;
        let (ox, oy) = (origin[0] as f32, origin[1] as f32);
        let mut near = [f32::INFINITY; TILE_AREA];
        // The current spline and the box of pixels it has reached: [x0, x1) × [y0, y1).
        let mut spline = NONE;
        let mut dirty = [TILE, 0, TILE, 0];
        let entries = bins.iter().rev().flat_map(|lists| lists[k].iter().rev());
        for e in entries {
            if e.spline != spline {
                if spline != NONE {
                    open -= self.composite(acc, &mut near, dirty, spline);
                    if open == 0 {
                        return true;
                    }
                }
                spline = e.spline;
                dirty = [TILE, 0, TILE, 0];
            }
            // The pixels whose centres may lie within the reach of the piece.
            let span = |lo: f32, hi: f32, o: f32, n: usize| {
                let a = (lo - o - r - 1.0).floor().max(0.0) as usize;
                let b = ((hi - o + r).floor() + 1.0).clamp(0.0, n as f32) as usize;
                (a, b)
            };
            let (x0, x1) = span(e.a[0].min(e.b[0]), e.a[0].max(e.b[0]), ox, w);
            let (y0, y1) = span(e.a[1].min(e.b[1]), e.a[1].max(e.b[1]), oy, h);
            if x0 >= x1 || y0 >= y1 {
                continue;
            }
            dirty = [
                dirty[0].min(x0),
                dirty[1].max(x1),
                dirty[2].min(y0),
                dirty[3].max(y1),
            ];
            let ab = [e.b[0] - e.a[0], e.b[1] - e.a[1]];
            let l2 = ab[0] * ab[0] + ab[1] * ab[1];
            for y in y0..y1 {
                let py = (origin[1] + y) as f32 + 0.5 - e.a[1];
                let row = &mut near[y * TILE + x0..y * TILE + x1];
                for (x, n) in (x0..x1).zip(row) {
                    let px = (origin[0] + x) as f32 + 0.5 - e.a[0];
                    let t = if l2 > 0.0 {
                        ((px * ab[0] + py * ab[1]) / l2).clamp(0.0, 1.0)
                    } else {
                        0.0
                    };
                    let (ex, ey) = (px - ab[0] * t, py - ab[1] * t);
                    let d2 = ex * ex + ey * ey;
                    if d2 < *n {
                        *n = d2;
                    }
                }
            }
        }
        if spline != NONE {
            open -= self.composite(acc, &mut near, dirty, spline);
        }
        open == 0
    }

    /// Spline `spline`'s coverage at the squared distances `near` within `dirty`
    /// composited under `acc` (nothing where a pixel is already opaque), `near` reset
    /// there: how many pixels it made opaque.
    fn composite(
        &self,
        acc: &mut [[f32; 4]],
        near: &mut [f32; TILE_AREA],
        dirty: [usize; 4],
        spline: u32,
    ) -> usize {
        let colour = self.style.palette.colour(spline as usize);
        let r = self.radius;
        let mut closed = 0;
        for y in dirty[2]..dirty[3] {
            for i in y * TILE + dirty[0]..y * TILE + dirty[1] {
                let d2 = std::mem::replace(&mut near[i], f32::INFINITY);
                if d2 == f32::INFINITY || acc[i][3] >= OPAQUE {
                    continue;
                }
                // The band [-r, r] across, filtered by a one-pixel box: the overlap of
                // [d - 1/2, d + 1/2] with it.
                let d = d2.sqrt();
                let cover = (r.min(d + 0.5) - (-r).max(d - 0.5)).clamp(0.0, 1.0);
                if cover <= 0.0 {
                    continue;
                }
                let c = &mut acc[i];
                let a = colour[3] * cover * (1.0 - c[3]);
                c[0] += colour[0] * a;
                c[1] += colour[1] * a;
                c[2] += colour[2] * a;
                c[3] += a;
                if c[3] >= OPAQUE {
                    closed += 1;
                }
            }
        }
        closed
    }
}

/// `splines` cut into at most `parts` consecutive runs of about as many samples each.
fn split(
    offsets: &[usize],
    splines: std::ops::Range<usize>,
    parts: usize,
) -> Vec<std::ops::Range<usize>> {
    let (lo, hi) = (offsets[splines.start], offsets[splines.end]);
    let each = (hi - lo).div_ceil(parts.max(1)).max(1);
    let mut runs = Vec::with_capacity(parts);
    let mut start = splines.start;
    for s in splines.clone() {
        if offsets[s + 1] - offsets[start] >= each {
            runs.push(start..s + 1);
            start = s + 1;
        }
    }
    if start < splines.end {
        runs.push(start..splines.end);
    }
    runs
}
