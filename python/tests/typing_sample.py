"""A script using hermite's public API as a typed program would: ``mypy --strict`` must pass
it against the installed package's stubs (test_typing.py), and it runs (on the CPU)."""

from typing import Any

import numpy as np
import numpy.typing as npt

import hermite


def scipy_classes() -> list[npt.NDArray[np.floating[Any]]]:
    x = np.linspace(0.0, 3.0, 7)
    y = np.sin(x)
    t = np.linspace(-0.5, 3.5, 11)
    natural = hermite.CubicSpline(x, y, bc_type="natural")
    pair = hermite.CubicSpline(x, y, bc_type=((1, 0.0), "not-a-knot"), extrapolate=False)
    hermite_spline = hermite.CubicHermiteSpline(x, y, np.cos(x), axis=0)
    pchip = hermite.PchipInterpolator(x, y, extrapolate=True, dtype=np.float32)
    akima = hermite.Akima1DInterpolator(x, y, method="makima")
    out = np.empty(t.shape)
    natural(t, 1, out=out)
    coefficients: npt.NDArray[np.float64] = natural.c
    knots: npt.NDArray[np.float64] = natural.x
    axis: int = akima.axis
    method: str = akima.method
    assert coefficients.shape == (4, 6) and knots.shape == (7,) and axis == 0
    assert method == "makima" and pair.bc_type != natural.bc_type
    return [out, pair(t), hermite_spline(t, nu=2), pchip(t, backend="cpu"), akima(t, 0, "periodic")]


def calculus() -> list[npt.NDArray[Any]]:
    """PPoly's methods, on a PPoly and on a spline (a PPoly too)."""
    x = np.linspace(0.0, 3.0, 7)
    spline = hermite.CubicSpline(x, np.sin(x), bc_type="natural")
    as_ppoly: hermite.PPoly = spline
    quartic = hermite.PPoly(np.ones((5, 2)), [0.0, 1.0, 2.0], extrapolate="periodic")
    fast = hermite.PPoly.construct_fast(quartic.c, quartic.x, axis=0)
    slope: hermite.PPoly = spline.derivative()
    area: hermite.PPoly = quartic.antiderivative(2)
    both: npt.NDArray[Any] = spline.integrate(0.0, 2.5, extrapolate=False)
    zeros: npt.NDArray[Any] = slope.roots()
    crossings: npt.NDArray[Any] = spline.solve(0.5, discontinuity=False)
    values, offsets = spline.solve(0.5, ragged=True)
    first: npt.NDArray[np.float64] = values[offsets[0]:offsets[1]]
    plain: hermite.PPoly = spline.to_ppoly()
    plain.extend(np.zeros((4, 1)), [4.0])
    assert isinstance(as_ppoly, hermite.PPoly) and fast.c.shape == (5, 2)
    assert np.allclose(first, crossings) and plain.x.shape == (8,)
    return [quartic(x, nu=3), area(x, 0, True), both, zeros, crossings, plain(x)]


def ragged_calculus() -> list[npt.NDArray[np.float64]]:
    """Curves' calculus, per spline."""
    points = np.random.default_rng(1).uniform(-1.0, 1.0, (9, 2))
    curves = hermite.Curves(points, np.array([0, 4]))
    lengths: npt.NDArray[np.float64] = curves.lengths()
    integrals: npt.NDArray[np.float64] = curves.integrate(0.0, np.array([1.0, 2.0]))
    values, offsets = curves.roots(0.0, dim=1)
    roots: npt.NDArray[np.float64] = values
    bounds: npt.NDArray[np.uint64] = offsets
    assert lengths.shape == (2,) and integrals.shape == (2, 2) and bounds.shape == (3,)
    return [lengths, integrals, roots]


def ragged() -> list[hermite.Samples]:
    points = np.random.default_rng(0).uniform(-1.0, 1.0, (9, 2))
    offsets = np.array([0, 4], dtype=np.uint64)
    curves = hermite.Curves(points, offsets, end=["natural", ("not-a-knot", (1, [0.0, 1.0]))],
                            knots="chordal")
    per_segment = curves.sample(8, derivatives=1, backend="cpu")
    within = curves.tessellate(0.01, backend="cpu", precision="f64")
    params = np.array([0.5, 1.5, 0.25])
    at = curves.at(params, np.array([0, 2]), extrapolate="clamp", backend="cpu")
    t: npt.NDArray[np.float64] | None = within.t
    first: npt.NDArray[np.floating[Any]] = per_segment.spline(0)
    dim: int = curves.dim
    assert len(curves) == 2 and dim == 2 and t is not None and first.shape[1] == 2
    return [per_segment, within, at]


def reports() -> bool:
    """Needs an adapter: type-checked, not run."""
    listed: list[dict[str, Any]] = hermite.adapters()
    report: dict[str, Any] = hermite.check(splines=40, seed=2, tolerance=0.01, samples=4)
    return bool(report["passed"]) and any(a["chosen"] for a in listed)


version: str = hermite.__version__
tolerance: float = hermite.F32_TOLERANCE

if __name__ == "__main__":
    print(len(scipy_classes()), len(calculus()), len(ragged_calculus()), len(ragged()), version,
          tolerance)
