//! The independent picture: tiny-skia strokes each spline's exact Bézier segments
//! ([`Curves::bezier_xy`]) on the CPU, round caps and joins, with rayon (one pixmap per
//! thread over a contiguous run of splines, composited in order onto white, which is what
//! drawing them one after another gives: source-over is associative). `hermite bench
//! --render` times it; `tests/render.rs` compares the GPU's picture with it.

use rayon::prelude::*;

use hermite::Curves;
use hermite::gpu::render::{Style, View};

/// Spline `s` of `curves` as a tiny-skia path in `view`'s pixels.
pub fn path(curves: &Curves, s: usize, view: &View) -> Option<tiny_skia::Path> {
    let mut pb = tiny_skia::PathBuilder::new();
    let px = |p: [f64; 2]| view.to_pixel(p).map(|v| v as f32);
    for k in 0..curves.segments(s) {
        let b = curves.bezier_xy(s, k).map(px);
        if k == 0 {
            pb.move_to(b[0][0], b[0][1]);
        }
        pb.cubic_to(b[1][0], b[1][1], b[2][0], b[2][1], b[3][0], b[3][1]);
    }
    if curves.is_closed(s) {
        pb.close();
    }
    pb.finish()
}

/// Splines `splines` of `curves` stroked onto `pixmap`.
fn stroke(
    pixmap: &mut tiny_skia::Pixmap,
    curves: &Curves,
    splines: std::ops::Range<usize>,
    view: &View,
    style: &Style,
) {
    let stroke = tiny_skia::Stroke {
        width: style.line_width(),
        line_cap: tiny_skia::LineCap::Round,
        line_join: tiny_skia::LineJoin::Round,
        ..Default::default()
    };
    let mut paint = tiny_skia::Paint {
        anti_alias: true,
        ..Default::default()
    };
    for s in splines {
        let [r, g, b, a] = style.palette().colour(s);
        paint.set_color(tiny_skia::Color::from_rgba(r, g, b, a).expect("colours in 0..1"));
        if let Some(p) = path(curves, s, view) {
            pixmap.stroke_path(&p, &paint, &stroke, tiny_skia::Transform::identity(), None);
        }
    }
}

/// `curves` drawn as `view` and `style` say, on white, by `threads` pixmaps in parallel
/// (1: one pixmap, no compositing): RGBA8, opaque.
pub fn draw(curves: &Curves, view: &View, style: &Style, threads: usize) -> tiny_skia::Pixmap {
    let [w, h] = view.size;
    let mut picture = tiny_skia::Pixmap::new(w, h).expect("a picture size tiny-skia takes");
    picture.fill(tiny_skia::Color::WHITE);
    let n = curves.len();
    let threads = threads.clamp(1, n.max(1));
    if threads == 1 {
        stroke(&mut picture, curves, 0..n, view, style);
        return picture;
    }
    let layers: Vec<tiny_skia::Pixmap> = (0..threads)
        .into_par_iter()
        .map(|t| {
            let mut layer = tiny_skia::Pixmap::new(w, h).expect("a picture size tiny-skia takes");
            stroke(
                &mut layer,
                curves,
                n * t / threads..n * (t + 1) / threads,
                view,
                style,
            );
            layer
        })
        .collect();
    for layer in &layers {
        picture.draw_pixmap(
            0,
            0,
            layer.as_ref(),
            &tiny_skia::PixmapPaint::default(),
            tiny_skia::Transform::identity(),
            None,
        );
    }
    picture
}
