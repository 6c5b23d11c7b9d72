// The render pass that puts the tile rasteriser's composited strokes (shaders/raster.wgsl)
// on the caller's target: a triangle over the whole target, each fragment its pixel's
// premultiplied colour, blended over what is there (rows outside the band give nothing).
struct Band { width: u32, first: u32, rows: u32, pad: u32 }
@group(0) @binding(0) var<uniform> band: Band;
@group(0) @binding(1) var<storage, read> accum: array<vec4<f32>>;

@vertex
fn vs_cover(@builtin(vertex_index) v: u32) -> @builtin(position) vec4<f32> {
    let corner = vec2<f32>(f32((v << 1u) & 2u), f32(v & 2u));
    return vec4<f32>(corner.x * 2.0 - 1.0, 1.0 - corner.y * 2.0, 0.0, 1.0);
}

@fragment
fn fs_resolve(@builtin(position) at: vec4<f32>) -> @location(0) vec4<f32> {
    let x = u32(at.x);
    let y = u32(at.y);
    if x >= band.width || y < band.first || y - band.first >= band.rows {
        return vec4<f32>(0.0);
    }
    return accum[(y - band.first) * band.width + x];
}
