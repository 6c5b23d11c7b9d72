//! SVG output: each spline as one `<path>` of its exact cubic Bézier segments (DESIGN §1:
//! b1 = P_i + h_i m_i / 3, b2 = P_{i+1} − h_i m_{i+1} / 3), x and y drawn, no sampling; the
//! `viewBox` is the batch's exact bounding box ([`Curves::bounds_xy`]), y pointing up.

use std::io::Write;

use crate::curves::Curves;

/// Writes the SVG document of `curves` (dims 2 to 4; the caller checks).
pub fn write(out: &mut dyn Write, curves: &Curves) -> std::io::Result<()> {
    let (lo, hi) = curves.bounds_xy();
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
            let b = curves.bezier_xy(s, k);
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
