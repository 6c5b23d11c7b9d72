"""Bad input raises ValueError (TypeError for wrong types) with the library's one-line
message naming the spline: never a PanicException, never an abort. The cases are those of
tests/bad_input.rs that an array interface can express."""

import numpy as np
import pytest

import hermite


def raises(exc, fragments, call):
    with pytest.raises(exc) as info:
        call()
    assert type(info.value).__name__ != "PanicException"
    text = str(info.value)
    assert "\n" not in text, text
    for f in fragments:
        assert f in text, (f, text)
    return text


P2 = np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 0.0]])


CURVES_CASES = [
    ("NaN point", dict(points=[[0, 0], [1, 1], [0, 0], [np.nan, 1]], offsets=[0, 2]),
     ["spline 1:", "point 1", "not finite", "NaN"]),
    ("infinite point", dict(points=[[0, 0], [np.inf, 1]], offsets=[0]),
     ["spline 0:", "point 1", "not finite", "inf"]),
    ("one point", dict(points=P2, offsets=[0, 2]), ["spline 1:", "got 1", "at least 2"]),
    ("periodic of one point", dict(points=[[0, 0]], offsets=[0], end="periodic"),
     ["spline 0:", "got 1", "periodic", "at least 2"]),
    ("coincident chordal", dict(points=[[0, 0], [1, 1], [1, 1], [2, 0]], offsets=[0],
                                knots="chordal"),
     ["spline 0:", "points 1 and 2", "coincide", "chordal"]),
    ("coincident centripetal", dict(points=[[0, 0], [1, 1], [1, 1], [2, 0]], offsets=[0],
                                    knots="centripetal"),
     ["spline 0:", "points 1 and 2", "coincide", "centripetal"]),
    ("periodic closing chord", dict(points=[[0, 0], [1, 1], [0, 0]], offsets=[0],
                                    end="periodic", knots="chordal"),
     ["spline 0:", "points 2 and 0", "coincide", "chordal"]),
    ("knots not increasing", dict(points=[[0], [1], [2]], offsets=[0], knots=[0, 2, 1]),
     ["spline 0:", "knots not increasing", "knot 2"]),
    ("knots equal", dict(points=[[0], [1], [2], [3]], offsets=[0], knots=[0, 1, 1, 2]),
     ["spline 0:", "knots not increasing", "knot 2"]),
    ("knots too close", dict(points=[[0], [1], [2], [3]], offsets=[0],
                             knots=[0, 1, 1.00000000000001, 2]),
     ["spline 0:", "knots 1 and 2", "too close"]),
    ("NaN knot", dict(points=[[0], [1], [2]], offsets=[0], knots=[0, np.nan, 2]),
     ["spline 0:", "knot 1", "not finite"]),
    ("unknown end", dict(points=[[0], [1], [2], [0], [1], [2]], offsets=[0, 3],
                         end=["natural", "loose"]),
     ["spline 1:", "unknown end", "loose"]),
    ("unknown side", dict(points=[[0], [1], [2]], offsets=[0],
                          end=({"third": [1]}, "natural")),
     ["spline 0:", "unknown end", "third"]),
    ("side of the wrong dim", dict(points=P2, offsets=[0], end=({"first": [1, 0, 0]}, "natural")),
     ["spline 0:", "first derivative at the start", "expected 2"]),
    ("NaN tangent", dict(points=[[0], [1], [2]], offsets=[0], tangents=[[0], [np.nan], [1]]),
     ["spline 0:", "tangent 1", "not finite"]),
    ("unknown knots", dict(points=[[0], [1], [2]], offsets=[0], knots="even"),
     ["unknown knots", "even"]),
    ("five coordinates", dict(points=np.zeros((2, 5)), offsets=[0]), ["5 coordinates", "1 to 4"]),
    ("offsets not from 0", dict(points=P2, offsets=[1]), ["offset 0 (1) is not 0"]),
    ("offsets decreasing", dict(points=P2, offsets=[0, 2, 1]), ["offset 2 (1) is not greater"]),
    ("offsets past the end", dict(points=P2, offsets=[0, 3]), ["offset 1 (3) is past the end"]),
    ("knots of the wrong count", dict(points=P2, offsets=[0], knots=[0, 1]),
     ["2 knots for 3 points"]),
    ("end per spline of the wrong count", dict(points=P2, offsets=[0], end=["natural"] * 2),
     ["2 end conditions for 1 splines"]),
]


@pytest.mark.parametrize("case", CURVES_CASES, ids=[c[0] for c in CURVES_CASES])
def test_curves_refuses(case):
    _, kwargs, fragments = case
    raises(ValueError, fragments, lambda: hermite.Curves(**kwargs))


def test_curves_beyond_f32_are_refused_where_f32_is_computed():
    # The f64 reference takes f64's whole range; the f32 output refuses it, naming the point.
    curves = hermite.Curves([[0, 0], [1e37, 1]], [0])
    assert np.isfinite(curves.sample(2, precision="f64").points).all()
    raises(ValueError, ["spline 0:", "point 1", "f32 range"], lambda: curves.sample(2))


def test_curves_wrong_types():
    raises(TypeError, ["offsets"], lambda: hermite.Curves(P2, [0.0, 1.5]))
    raises(TypeError, ["complex"], lambda: hermite.Curves(P2.astype(complex), [0]))
    raises(TypeError, ["expected a name"], lambda: hermite.Curves(P2, [0], end=3))


def test_sampling_refusals():
    c = hermite.Curves(P2, [0])
    raises(ValueError, ["samples per segment must be at least 1"], lambda: c.sample(0, backend="cpu"))
    for t in (0.0, -1.0, np.inf, np.nan):
        raises(ValueError, ["tolerance", "positive and finite"],
               lambda: c.tessellate(t, backend="cpu"))
    raises(ValueError, ["spline 0:", "parameter 1 is not finite (NaN)"],
           lambda: c.at([0.5, np.nan], [0], backend="cpu"))
    raises(ValueError, ["extrapolate"], lambda: c.at([0.5], [0], extrapolate="wrap"))
    raises(ValueError, ["derivatives=3"], lambda: c.sample(4, derivatives=3, backend="cpu"))
    raises(ValueError, ["backend='tpu'"], lambda: c.sample(4, backend="tpu"))
    raises(ValueError, ["precision"], lambda: c.sample(4, backend="cpu", precision="f16"))


def test_scipy_classes_refuse_with_the_spline_named():
    x = np.arange(4.0)
    raises(ValueError, ["spline 0:", "point 2", "not finite"],
           lambda: hermite.CubicSpline(x, [0, 1, np.nan, 2]))
    raises(ValueError, ["spline 0:", "knots not increasing"],
           lambda: hermite.CubicSpline([0, 2, 1, 3], [0, 1, 2, 3]))
    raises(ValueError, ["spline 0:", "knot", "not finite"],
           lambda: hermite.CubicSpline([0, np.nan, 2, 3], [0, 1, 2, 3]))
    raises(ValueError, ["at least 2"], lambda: hermite.CubicSpline([0.0], [1.0]))
    raises(ValueError, ["doesn't match"], lambda: hermite.CubicSpline(x, np.zeros(5)))
    raises(ValueError, ["identical"],
           lambda: hermite.CubicSpline(x, [0, 1, 2, 3], bc_type="periodic"))
    raises(ValueError, ["not allowed"], lambda: hermite.CubicSpline(x, x, bc_type="loose"))
    raises(ValueError, ["order must be 1 or 2"],
           lambda: hermite.CubicSpline(x, x, bc_type=((3, 0.0), "natural")))
    raises(ValueError, ["deriv_value"],
           lambda: hermite.CubicSpline(x, np.zeros((4, 2)), bc_type=((1, [1, 2, 3]), "natural")))
    raises(ValueError, ["dydx"],
           lambda: hermite.CubicHermiteSpline(x, x, np.zeros(3)))
    raises(ValueError, ["axis=1"], lambda: hermite.CubicSpline(np.zeros((2, 4)) + x, np.zeros((2, 4))))
    raises(ValueError, ["real values"], lambda: hermite.PchipInterpolator(x, x + 1j))
    raises(ValueError, ["real values"], lambda: hermite.CubicSpline(x + 1j, x))
    raises(TypeError, ["dtype"], lambda: hermite.CubicSpline(x, x, dtype=np.int32))
    raises(NotImplementedError, ["method"], lambda: hermite.Akima1DInterpolator(x, x, method="x"))
    # the batch names the spline (the row of x) at fault
    xb = np.stack([x, x, [0, 1, 1, 2]])
    raises(ValueError, ["spline 2:", "knots not increasing"],
           lambda: hermite.CubicSpline(xb, np.zeros((3, 4, 5)), axis=1))
    yb = np.zeros((3, 4, 6))
    yb[1, 2, 5] = np.inf
    raises(ValueError, ["spline 1:", "not finite"],
           lambda: hermite.CubicSpline(np.stack([x] * 3), yb, axis=1))


def test_calls_refuse():
    s = hermite.CubicSpline(np.arange(4.0), np.arange(4.0))
    raises(ValueError, ["negative"], lambda: s(0.5, -1))
    raises(ValueError, ["nu=0.5"], lambda: s(0.5, 0.5))
    raises(ValueError, ["extrapolate"], lambda: s(0.5, 0, "sometimes"))
    raises(ValueError, ["backend"], lambda: s(0.5, backend="tpu"))
    b = hermite.CubicSpline(np.stack([np.arange(4.0)] * 2), np.zeros((2, 4)), axis=1)
    raises(ValueError, ["shape (m,) or (2, m)"], lambda: b(np.zeros((3, 2))))


def test_tangents_with_an_end_are_refused():
    # Tangents give every slope: an end condition beside them would be silently unused.
    for end in ("periodic", "clamped", ["natural"], ("natural", "natural")):
        raises(ValueError, ["end=", "tangents"],
               lambda: hermite.Curves([[0.0], [1.0], [2.0]], [0], end=end,
                                      tangents=[[1.0], [1.0], [1.0]]))
    c = hermite.Curves([[0.0], [1.0], [2.0]], [0], tangents=[[1.0], [1.0], [1.0]])
    assert len(c) == 1
