"""SciPy 1.17's own test classes, collected here with hermite's classes in
``scipy.interpolate``'s place (see conftest.py): every test passes but those in skips.txt.
"""

import pytest

pytest.importorskip("scipy.interpolate.tests.test_polyint",
                    reason="this SciPy ships no tests")

from scipy.interpolate.tests.test_interpolate import (  # noqa: E402
    TestAkima1DInterpolator,
    TestPPoly,
)
from scipy.interpolate.tests.test_polyint import (  # noqa: E402
    TestCubicSpline,
    TestPCHIP,
    TestZeroSizeArrays,
)

__all__ = [
    "TestCubicSpline",
    "TestPCHIP",
    "TestAkima1DInterpolator",
    "TestZeroSizeArrays",
    "TestPPoly",
]


def test_hermite_stands_in_for_scipy_publicly_only():
    """SciPy's test modules see hermite's classes; SciPy's private modules and, after
    their import, its public namespace keep SciPy's."""
    import scipy.interpolate as si
    import scipy.interpolate._cubic as cubic
    import scipy.interpolate._interpolate as interpolate
    from scipy.interpolate.tests import test_interpolate, test_polyint

    import hermite

    assert test_polyint.CubicSpline is hermite.CubicSpline
    assert test_polyint.pchip is hermite.PchipInterpolator
    assert test_interpolate.PPoly is hermite.PPoly
    assert test_interpolate.Akima1DInterpolator is hermite.Akima1DInterpolator
    # Only while SciPy's test modules were imported: the rest of the session has SciPy's.
    assert si.CubicSpline is cubic.CubicSpline
    assert cubic.CubicSpline is not hermite.CubicSpline
    assert interpolate.PPoly is not hermite.PPoly
