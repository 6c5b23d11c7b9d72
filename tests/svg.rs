//! `hermite eval --format svg`: the SVG parsed back with kurbo (an independent parser)
//! gives, for every spline, Bézier segments that are the spline's own cubics to 1e-9
//! relative, at many parameters; the `viewBox` holds every curve and is tight; bad uses are
//! one-line errors that write nothing.

mod common;

use kurbo::{BezPath, ParamCurve, ParamCurveExtrema, PathEl};

use common::{assert_success, hermite, stderr_lines};
use hermite::io::Defaults;

/// The `d` and `viewBox` attributes of the document.
fn attributes(svg: &str, name: &str) -> Vec<String> {
    let key = format!(" {name}=\"");
    svg.match_indices(&key)
        .map(|(at, _)| {
            let rest = &svg[at + key.len()..];
            rest[..rest.find('"').unwrap()].to_string()
        })
        .collect()
}

#[test]
fn svg_paths_are_the_splines_exact_cubics() {
    let dir = common::temp_dir();
    for dim in [2, 3, 4] {
        let input = dir.path().join(format!("in{dim}.json"));
        let batch = common::random::mixed(dim, 60, 40 + dim as u64);
        let curves = common::write_input(&input, &batch, common::mixed_knots);
        // The input as the binary reads it back (its own rounding of the JSON text).
        let text = std::fs::read_to_string(&input).unwrap();
        let curves_read =
            hermite::solve(hermite::io::json::parse(&text, &Defaults::default()).unwrap());
        assert_eq!(curves.len(), curves_read.len());
        let out = dir.path().join(format!("out{dim}.svg"));
        let o = hermite(
            &["eval", input.to_str().unwrap(), "-o", out.to_str().unwrap()],
            &[],
        );
        assert_success(&o, "eval -o OUT.svg");
        let svg = std::fs::read_to_string(&out).unwrap();
        let paths = attributes(&svg, "d");
        assert_eq!(paths.len(), curves.len(), "one path per spline");
        let view: Vec<f64> = attributes(&svg, "viewBox")[0]
            .split(' ')
            .map(|v| v.parse().unwrap())
            .collect();
        // y points up: the viewBox is (x0, -y1, width, height) of the data's box.
        let (x0, x1, y0, y1) = (view[0], view[0] + view[2], -view[1] - view[3], -view[1]);
        let mut seen = [
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        for (s, d) in paths.iter().enumerate() {
            let c = &curves_read;
            let path = BezPath::from_svg(d).unwrap_or_else(|e| panic!("spline {s}: {e:?}"));
            let cubics: Vec<kurbo::CubicBez> = path
                .elements()
                .windows(2)
                .filter_map(|w| match (w[0], w[1]) {
                    (PathEl::MoveTo(p0) | PathEl::CurveTo(_, _, p0), PathEl::CurveTo(a, b, p3)) => {
                        Some(kurbo::CubicBez::new(p0, a, b, p3))
                    }
                    _ => None,
                })
                .collect();
            assert_eq!(
                cubics.len(),
                c.segments(s),
                "spline {s}: one cubic per segment"
            );
            assert_eq!(
                matches!(path.elements().last(), Some(PathEl::ClosePath)),
                c.is_closed(s),
                "spline {s}: closed paths for periodic splines"
            );
            let x = c.knots(s);
            let scale = c.points(s).iter().fold(1e-300f64, |m, v| m.max(v.abs()));
            for (k, cubic) in cubics.iter().enumerate() {
                for j in 0..=16 {
                    let u = f64::from(j) / 16.0;
                    let want = c.eval(s, x[k] + u * (x[k + 1] - x[k])).value;
                    let got = cubic.eval(u);
                    let err = (got.x - want[0]).abs().max((got.y - want[1]).abs());
                    assert!(
                        err <= 1e-9 * scale,
                        "spline {s} segment {k} u {u}: {got:?} vs {want:?}"
                    );
                }
                // kurbo's own exact extrema of the cubic.
                let b = cubic.bounding_box();
                seen = [
                    seen[0].min(b.x0),
                    seen[1].max(b.x1),
                    seen[2].min(b.y0),
                    seen[3].max(b.y1),
                ];
            }
        }
        // The viewBox is the curves' exact bounding box, as kurbo finds it.
        let size = (x1 - x0).max(y1 - y0);
        for (edge, got) in [(x0, seen[0]), (x1, seen[1]), (y0, seen[2]), (y1, seen[3])] {
            assert!(
                (edge - got).abs() <= 1e-9 * size,
                "box edge {edge}, curves reach {got}"
            );
        }
    }
}

#[test]
fn svg_refuses_what_it_cannot_draw() {
    let dir = common::temp_dir();
    let one = dir.path().join("one.json");
    std::fs::write(&one, r#"{"splines":[{"points":[[0],[1],[3]]}]}"#).unwrap();
    let two = dir.path().join("two.json");
    std::fs::write(&two, r#"{"splines":[{"points":[[0,0],[1,1],[3,0]]}]}"#).unwrap();
    let out = dir.path().join("out.svg");
    let o = out.to_str().unwrap();
    for (input, extra, want) in [
        (&one, &[][..], "1 coordinate"),
        (&two, &["--samples", "4"][..], "do not apply"),
        (&two, &["--derivatives"][..], "do not apply"),
        (&two, &["--tolerance", "0.1"][..], "do not apply"),
        (&two, &["--precision", "f64"][..], "do not apply"),
    ] {
        let mut args = vec!["eval", input.to_str().unwrap(), "-o", o];
        args.extend_from_slice(extra);
        let r = hermite(&args, &[]);
        assert_eq!(r.status.code(), Some(2), "{args:?}");
        let lines = stderr_lines(&r);
        assert_eq!(lines.len(), 1, "{args:?}: {lines:?}");
        assert!(lines[0].contains(want), "{args:?}: {lines:?}");
        assert!(!out.exists(), "{args:?} wrote {o}");
    }
    // --format svg to standard output works too.
    let r = hermite(&["eval", two.to_str().unwrap(), "--format", "svg"], &[]);
    assert_success(&r, "svg to standard output");
    assert!(String::from_utf8(r.stdout).unwrap().starts_with("<svg "));
}
