"""hermite.Curves against the command: the same input written as NPY files and evaluated by
`hermite eval` (the binary in HERMITE_BIN, which .ci/run sets) must give the same arrays
as the Python call, byte for byte on the CPU backend."""

import json
import os
import subprocess
import tempfile
from pathlib import Path

import numpy as np
import pytest

import hermite

from conftest import require_gpu


def binary():
    path = os.environ.get("HERMITE_BIN")
    if path:
        assert Path(path).is_file(), f"HERMITE_BIN={path} is not a file"
        return path
    root = Path(__file__).resolve().parents[2]
    # The newer of the two builds.
    found = [p for p in (root / "target" / "debug" / "hermite", root / "target" / "release" / "hermite")
             if p.is_file()]
    if found:
        return str(max(found, key=lambda p: p.stat().st_mtime))
    pytest.skip("SKIPPED: no hermite binary (set HERMITE_BIN, or cargo build)")


def batch(seed=0, splines=40, dim=2):
    rng = np.random.default_rng(seed)
    lengths = rng.integers(2, 12, splines)
    offsets = np.concatenate([[0], np.cumsum(lengths)[:-1]]).astype(np.uint64)
    points = rng.uniform(-3, 3, (int(lengths.sum()), dim))
    return points, offsets, lengths


def run(tmp_path, points, offsets, args, knots=None, params=None):
    tmp_path = Path(tempfile.mkdtemp(dir=tmp_path))
    np.save(tmp_path / "in.npy", points)
    np.save(tmp_path / "in.offsets.npy", offsets)
    if knots is not None:
        np.save(tmp_path / "in.knots.npy", knots)
    cmd = [binary(), "eval", str(tmp_path / "in.npy"), "-o", str(tmp_path / "out.npy"),
           "--backend", "cpu"] + args
    if params is not None:
        values, poff = params
        np.save(tmp_path / "p.npy", values)
        np.save(tmp_path / "p.offsets.npy", poff)
        cmd += ["--at", str(tmp_path / "p.npy")]
    done = subprocess.run(cmd, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    load = lambda name: np.load(tmp_path / name) if (tmp_path / name).exists() else None
    return {name: load(f"out{suffix}.npy") for name, suffix in
            [("points", ""), ("offsets", ".offsets"), ("t", ".t"),
             ("derivatives", ".derivatives"), ("second_derivatives", ".second_derivatives")]}


def same(result, files, with_t):
    for name in ("points", "offsets", "derivatives", "second_derivatives"):
        got, want = getattr(result, name), files[name]
        if want is None:
            assert got is None, name
            continue
        assert got.dtype == want.dtype and got.shape == want.shape, name
        np.testing.assert_array_equal(got, want, err_msg=name)
    if with_t:
        np.testing.assert_array_equal(result.t, files["t"])
    else:
        assert result.t is None and files["t"] is None


@pytest.mark.parametrize("end", ["natural", "not-a-knot", "periodic", "catmull-rom", "pchip",
                                 "makima", "clamped"])
@pytest.mark.parametrize("knots", ["uniform", "chordal", "centripetal"])
def test_sample_matches_the_command(tmp_path, end, knots):
    points, offsets, _ = batch(1)
    files = run(tmp_path, points, offsets,
                ["--samples", "7", "--derivatives", "2", "--end", end, "--knots", knots])
    c = hermite.Curves(points, offsets, end=end, knots=knots)
    same(c.sample(7, derivatives=2, backend="cpu"), files, with_t=False)


@pytest.mark.parametrize("dim", [1, 2, 3, 4])
def test_tessellate_and_precision_f64_match_the_command(tmp_path, dim):
    points, offsets, _ = batch(2, dim=dim)
    c = hermite.Curves(points, offsets)
    files = run(tmp_path, points, offsets, ["--tolerance", "0.01", "--derivatives"])
    same(c.tessellate(0.01, derivatives=1, backend="cpu"), files, with_t=True)
    files = run(tmp_path, points, offsets, ["--samples", "5", "--precision", "f64"])
    got = c.sample(5, backend="cpu", precision="f64")
    assert got.points.dtype == np.float64
    same(got, files, with_t=False)


@pytest.mark.parametrize("extrapolate", ["extend", "clamp", "nan"])
def test_at_matches_the_command(tmp_path, extrapolate):
    points, offsets, lengths = batch(3)
    rng = np.random.default_rng(4)
    counts = rng.integers(0, 9, len(offsets))
    poff = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.uint64)
    values = rng.uniform(-2, 13, int(counts.sum()))
    files = run(tmp_path, points, offsets, ["--extrapolate", extrapolate, "--derivatives", "2"],
                params=(values, poff))
    c = hermite.Curves(points, offsets)
    same(c.at(values, poff, extrapolate=extrapolate, derivatives=2, backend="cpu"), files,
         with_t=True)


@pytest.mark.parametrize("end", ["natural", "periodic"])
def test_per_point_knots_match_the_command(tmp_path, end):
    points, offsets, lengths = batch(5)
    rng = np.random.default_rng(6)
    knots = np.concatenate([np.cumsum(rng.uniform(0.1, 2.0, n)) for n in lengths])
    files = run(tmp_path, points, offsets, ["--samples", "6", "--end", end], knots=knots)
    c = hermite.Curves(points, offsets, end=end, knots=knots)
    same(c.sample(6, backend="cpu"), files, with_t=False)


def test_ends_per_spline_and_pairs():
    points = np.array([[0.0, 0], [1, 2], [3, 3], [6, 3], [8, 0]] * 3)
    ends = ["natural", ({"first": [1.0, 0.0]}, (2, [0.0, 1.0])), "periodic"]
    c = hermite.Curves(points, [0, 5, 10], end=ends)
    s = c.sample(4, backend="cpu", precision="f64")
    assert s.offsets.tolist() == [0, 17, 34]
    assert len(s) == 17 + 17 + 21
    # the five-point example (DESIGN.md §1): p(0.5) = (0.433036, 1.09375)
    at = c.at([0.5], [0, 1, 1], backend="cpu", precision="f64")
    np.testing.assert_allclose(at.points[0], [0.433036, 1.09375], atol=1e-6)
    # a pair's first derivative at the start is as given
    d = c.at([0.0], [0, 0, 1], derivatives=1, backend="cpu", precision="f64")
    np.testing.assert_allclose(d.derivatives[0], [1.0, 0.0], atol=1e-12)


def test_gpu_agrees_with_the_reference():
    if not require_gpu():
        return
    points, offsets, _ = batch(7, splines=300)
    c = hermite.Curves(points, offsets, knots="chordal")
    ref = c.sample(9, derivatives=2, backend="cpu", precision="f64")
    gpu = c.sample(9, derivatives=2, backend="gpu")
    assert gpu.points.dtype == np.float32
    scale = np.abs(ref.points).max()
    assert np.abs(gpu.points - ref.points).max() <= 100 * hermite.F32_TOLERANCE * scale
    placed = c.tessellate(0.01, backend="gpu")
    assert placed.t.shape == (len(placed),)
    r = c._curves.compare(9, "gpu", 0.01)
    assert r["passed"], r
    report = hermite.check(splines=400, seed=3, tolerance=0.01)
    assert report["passed"], report
    assert any(a["chosen"] for a in hermite.adapters())
    x = np.cumsum(np.ones(20))
    y = np.sin(x)[:, None] * [1, 2, 3]
    s = hermite.CubicSpline(x, y, dtype=np.float32, backend="gpu")
    t = np.linspace(0, 21, 100)
    want = hermite.CubicSpline(x, y)(t)
    assert np.abs(s(t) - want).max() <= 100 * hermite.F32_TOLERANCE * np.abs(want).max()


def test_adapters_are_info_json():
    # The same list, key for key and value for value, as the command's `info --json`.
    out = subprocess.run([binary(), "info", "--json"], check=True, capture_output=True,
                         text=True).stdout
    assert hermite.adapters() == json.loads(out)["adapters"]


def test_check_is_check_json():
    if not require_gpu():
        return
    # The same dict as `check --json` for the same options: every key, every figure (the
    # same random batches on the same adapter), all but the time it took.
    for tolerance in (None, 0.01):
        args = ["check", "--json", "--splines", "120", "--seed", "4", "--samples", "5"]
        if tolerance is not None:
            args += ["--tolerance", str(tolerance)]
        out = subprocess.run([binary()] + args, check=True, capture_output=True,
                             text=True).stdout
        want = json.loads(out)
        got = hermite.check(splines=120, seed=4, samples=5, tolerance=tolerance)
        assert got.keys() == want.keys()
        assert got["seconds"] > 0
        del got["seconds"], want["seconds"]
        assert got == want
