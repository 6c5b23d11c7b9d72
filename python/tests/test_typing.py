"""Packaging: the installed package carries its stubs (``py.typed``, ``__init__.pyi``,
``_hermite.pyi``, ``_ppoly.pyi``), they agree with the running code (mypy's ``stubtest``),
type a script using the public API under ``mypy --strict`` and reject wrong calls;
``__version__`` is the package's metadata."""

import importlib.metadata
import re
import subprocess
import sys
from pathlib import Path

import pytest

import hermite

HERE = Path(__file__).resolve().parent
STUBS = ("hermite/py.typed", "hermite/__init__.pyi", "hermite/_hermite.pyi",
         "hermite/_ppoly.pyi")


def run_mypy(args, cwd):
    """mypy (a test dependency: .ci/run installs it) on the installed package, from a folder
    outside the source tree so that the package is the one installed."""
    try:
        import mypy  # noqa: F401
    except ImportError:
        raise AssertionError("mypy is not installed: pip install mypy (python/pyproject.toml's "
                             "test extra)") from None
    return subprocess.run([sys.executable, "-m", *args], cwd=cwd, capture_output=True,
                          text=True, timeout=600)


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    """One mypy cache for the module's runs: numpy's stubs are read once."""
    return str(tmp_path_factory.mktemp("mypy-cache"))


def test_the_installed_package_carries_its_stubs():
    package = Path(hermite.__file__).parent
    for name in STUBS:
        assert (package.parent / name).is_file(), name
    # Installed from the wheel: its RECORD lists them.
    recorded = {str(f) for f in importlib.metadata.files("hermite") or []}
    assert set(STUBS) <= recorded, sorted(recorded)


def test_stubs_agree_with_the_running_package(tmp_path):
    r = run_mypy(["mypy.stubtest", "hermite"], tmp_path)
    assert r.returncode == 0, r.stdout + r.stderr


def test_mypy_strict_types_the_sample(tmp_path, cache):
    sample = HERE / "typing_sample.py"
    r = run_mypy(["mypy", "--strict", "--cache-dir", cache, str(sample)], tmp_path)
    assert r.returncode == 0, r.stdout + r.stderr
    # ... and the sample runs.
    done = subprocess.run([sys.executable, str(sample)], cwd=tmp_path, capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 0, done.stderr


def test_mypy_strict_rejects_wrong_calls(tmp_path, cache):
    # The stubs are read (not Any): each line below is one error.
    bad = tmp_path / "bad.py"
    bad.write_text(
        "import hermite\n"
        "hermite.check(splines='many')\n"
        "name: str = hermite.CubicSpline([0.0, 1.0], [0.0, 1.0]).c\n"
        "hermite.Curves([[0.0], [1.0]], [0]).sample(backend='tpu')\n"
        "hermite.Akima1DInterpolator([0.0, 1.0], [0.0, 1.0], 0, 'makima')\n"
    )
    r = run_mypy(["mypy", "--strict", "--cache-dir", cache, str(bad)], tmp_path)
    lines = {int(m.group(1)) for m in re.finditer(r"bad\.py:(\d+): error", r.stdout)}
    assert lines == {2, 3, 4, 5}, r.stdout + r.stderr


def test_version_is_the_package_metadata():
    assert hermite.__version__ == importlib.metadata.version("hermite")
    text = (HERE.parent / "pyproject.toml").read_text()
    declared = re.search(r'^version = "([^"]+)"', text, re.M).group(1)
    assert hermite.__version__ == declared
