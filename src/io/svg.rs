//! SVG output: each spline as one `<path>` of its exact cubic Bézier segments (DESIGN §1:
//! b1 = P_i + h_i m_i / 3, b2 = P_{i+1} − h_i m_{i+1} / 3), x and y drawn, no sampling; the
//! `viewBox` is the batch's exact bounding box, y pointing up.

use std::io::Write;

use crate::basis::bezier;
use crate::curves::Curves;

/// The Bézier control points (x, y) of segment `k` of spline `s`.
fn control(curves: &Curves, s: usize, k: usize) -> [[f64; 2]; 4] {
    let (x, p, m, d) = (
        curves.knots(s),
        curves.points(s),
        curves.slopes(s),
        curves.dim(),
    );
    let h = x[k + 1] - x[k];
    let axis = |c: usize| {
        bezier(
            p[k * d + c],
            h * m[k * d + c],
            h * m[(k + 1) * d + c],
            p[(k + 1) * d + c],
        )
    };
    let (bx, by) = (axis(0), axis(1));
    std::array::from_fn(|i| [bx[i], by[i]])
}

/// The range of one coordinate of a cubic Bézier over [0, 1]: its ends and the zeros of
/// its derivative inside.
fn range(b: [f64; 4]) -> (f64, f64) {
    let at = |u: f64| {
        let v = 1.0 - u;
        v * v * v * b[0] + 3.0 * v * v * u * b[1] + 3.0 * v * u * u * b[2] + u * u * u * b[3]
    };
    // B'(u) / 3 = a u² + 2 c u + e.
    let (a, c, e) = (
        b[3] - 3.0 * b[2] + 3.0 * b[1] - b[0],
        b[2] - 2.0 * b[1] + b[0],
        b[1] - b[0],
    );
    let mut roots = Vec::with_capacity(2);
    if a.abs() > 1e-12 * (c.abs() + e.abs()) {
        let disc = c * c - a * e;
        if disc >= 0.0 {
            let r = disc.sqrt();
            roots.extend([(-c + r) / a, (-c - r) / a]);
        }
    } else if c != 0.0 {
        roots.push(-e / (2.0 * c));
    }
    roots
        .into_iter()
        .filter(|u| *u > 0.0 && *u < 1.0)
        .map(at)
        .chain([b[0], b[3]])
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        })
}

/// Writes the SVG document of `curves` (dims 2 to 4; the caller checks).
pub fn write(out: &mut dyn Write, curves: &Curves) -> std::io::Result<()> {
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    for s in 0..curves.len() {
        for k in 0..curves.segments(s) {
            let b = control(curves, s, k);
            for c in 0..2 {
                let (a, z) = range(b.map(|p| p[c]));
                lo[c] = lo[c].min(a);
                hi[c] = hi[c].max(z);
            }
        }
    }
    if curves.is_empty() {
        (lo, hi) = ([0.0; 2], [1.0; 2]);
    }
    // A batch of points or of one horizontal line still gets an area to show.
    let size = (hi[0] - lo[0]).max(hi[1] - lo[1]);
    let size = if size > 0.0 {
        size
    } else {
        lo[0].abs().max(lo[1].abs()).max(1.0)
    };
    for c in 0..2 {
        if hi[c] - lo[c] < 1e-6 * size {
            (lo[c], hi[c]) = (lo[c] - 0.5e-3 * size, hi[c] + 0.5e-3 * size);
        }
    }
    writeln!(
        out,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"{} {} {} {}\">",
        lo[0],
        -hi[1],
        hi[0] - lo[0],
        hi[1] - lo[1]
    )?;
    writeln!(
        out,
        "<g transform=\"scale(1,-1)\" fill=\"none\" stroke-width=\"1.5\" stroke-linecap=\"round\" stroke-linejoin=\"round\">"
    )?;
    for s in 0..curves.len() {
        // Colours a golden angle apart, so that neighbours differ.
        let hue = (s as f64 * 137.507_764) % 360.0;
        write!(
            out,
            "<path stroke=\"hsl({hue:.1},70%,40%)\" vector-effect=\"non-scaling-stroke\" d=\""
        )?;
        for k in 0..curves.segments(s) {
            let b = control(curves, s, k);
            if k == 0 {
                write!(out, "M{} {}", b[0][0], b[0][1])?;
            }
            write!(
                out,
                " C{} {} {} {} {} {}",
                b[1][0], b[1][1], b[2][0], b[2][1], b[3][0], b[3][1]
            )?;
        }
        if curves.is_closed(s) {
            write!(out, " Z")?;
        }
        writeln!(out, "\"/>")?;
    }
    writeln!(out, "</g>\n</svg>")
}
