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
    print(len(scipy_classes()), len(ragged()), version, tolerance)
