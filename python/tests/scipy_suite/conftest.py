"""SciPy's own tests, with hermite's classes in SciPy's place.

While SciPy's test modules are imported (here, before any test is collected), hermite's
classes (and the alias ``pchip``) are in ``scipy.interpolate``'s public namespace, and
only there, so that those modules bind them; then SciPy's own are put back for the rest
of the session (the other test files compare against them). SciPy's private modules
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
    "PPoly": hermite.PPoly,
    "CubicHermiteSpline": hermite.CubicHermiteSpline,
    "CubicSpline": hermite.CubicSpline,
    "PchipInterpolator": hermite.PchipInterpolator,
    "Akima1DInterpolator": hermite.Akima1DInterpolator,
    "pchip": hermite.PchipInterpolator,
}

_theirs = {}
for _name, _cls in REPLACED.items():
    _theirs[_name] = getattr(si, _name)
    if _theirs[_name] in xp_capabilities_table:
        xp_capabilities_table[_cls] = xp_capabilities_table[_theirs[_name]]
    setattr(si, _name, _cls)
try:
    # SciPy's test modules bind the public names when imported: hermite's, from here on.
    import scipy.interpolate.tests.test_interpolate  # noqa: F401
    import scipy.interpolate.tests.test_polyint  # noqa: F401
except ImportError:  # pragma: no cover - SciPy without its tests
    pass
finally:
    # The rest of the session (python/tests/test_scipy.py's references) sees SciPy's own.
    for _name, _cls in _theirs.items():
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
