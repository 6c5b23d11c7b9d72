"""SciPy's own tests, with hermite's classes in SciPy's place.

Before any SciPy test module is imported, hermite's classes (and the alias ``pchip``) are
put into ``scipy.interpolate``'s public namespace only: SciPy's private modules
(``scipy.interpolate._cubic``, ``_interpolate``, ...) keep SciPy's own classes, so SciPy's
own functions (``pchip_interpolate``, ``make_interp_spline``, ...) behave as SciPy's. SciPy's
array-API marks are keyed by class in ``xp_capabilities_table``: hermite's classes get the
entries of the classes they stand in for. The ``xp`` fixture is SciPy's own (NumPy only,
as without ``SCIPY_ARRAY_API``). ``skips.txt`` lists the test ids left out, with reasons.
"""

from pathlib import Path

import pytest
import scipy.interpolate as si
from scipy._lib._array_api import xp_capabilities_table

import hermite

try:
    import scipy.conftest as _scipy_conftest
except ImportError:  # pragma: no cover - SciPy without its tests
    _scipy_conftest = None

#: SciPy's public name -> hermite's class standing in for it.
REPLACED = {
    "PPoly": getattr(hermite, "PPoly", None),
    "CubicHermiteSpline": hermite.CubicHermiteSpline,
    "CubicSpline": hermite.CubicSpline,
    "PchipInterpolator": hermite.PchipInterpolator,
    "Akima1DInterpolator": hermite.Akima1DInterpolator,
    "pchip": hermite.PchipInterpolator,
}

for _name, _cls in REPLACED.items():
    if _cls is None:  # not in this build of hermite
        continue
    _theirs = getattr(si, _name)
    if _theirs in xp_capabilities_table:
        xp_capabilities_table[_cls] = xp_capabilities_table[_theirs]
    setattr(si, _name, _cls)

if _scipy_conftest is not None:
    xp = _scipy_conftest.xp  # noqa: F401 - SciPy's fixture, registered here


def _skips():
    """The test ids (relative to this folder's module) left out, each with its reason."""
    skips = {}
    for line in (Path(__file__).parent / "skips.txt").read_text().splitlines():
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        test_id, _, reason = line.partition(" ")
        skips[test_id] = reason.strip() or "listed in skips.txt"
    return skips


SKIPS = _skips()


def pytest_configure(config):
    if _scipy_conftest is not None:
        _scipy_conftest.pytest_configure(config)


def pytest_collection_modifyitems(config, items):
    for item in items:
        if "scipy_suite" not in str(item.path):
            continue
        name = item.nodeid.split("::", 1)[1]
        reason = SKIPS.get(name) or SKIPS.get(name.split("[", 1)[0])
        if reason:
            item.add_marker(pytest.mark.skip(reason=f"skips.txt: {reason}"))
