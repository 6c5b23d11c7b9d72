"""hermite against its peers, and against the library it wraps, side by side in one run.

    python python/bench.py [--runs 5] [--quick] [--no-peers] [--hermite-bin PATH]
                           [--markdown | --json]

A benchmark, not a test: every figure is the median of --runs runs with fresh output
arrays (after one warm-up call for the peers that compile), each job's peers timed in the
same run on the same host (named in the first line). Each peer by its fastest route:
SciPy's one call over the batch; interpax's ``CubicSpline(x, y, axis=0, bc_type=...,
check=False)`` built and called under ``jax.jit`` (one call over the batch on shared
knots, ``jax.jit(jax.vmap(...))`` of the same on own knots); torch a batched Thomas solve
(torch has no spline). A peer that is missing or fails is a row that says so
(``pip install jax interpax torch`` to include them; --no-peers leaves them out). The
library's own figures for the same batch come from ``hermite bench --json`` (--hermite-bin,
else $HERMITE_BIN, else ``hermite`` on the PATH). --quick shrinks every job tenfold.
"""

import argparse
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

# The installed package, not the source tree beside this file (which has no compiled part).
sys.path = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

import numpy as np
import scipy
import scipy.interpolate as si

import hermite

NOT_INSTALLED = "not installed"


def host():
    name = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    name = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return f"{name}, {os.cpu_count()} logical CPUs, Python {platform.python_version()}, " \
           f"NumPy {np.__version__}, SciPy {scipy.__version__}"


def median_time(f, runs, warm_up=False):
    if warm_up:
        f()
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        f()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


class Peers:
    """The optional peers, imported once: a module, or None when not installed (or left
    out by --no-peers, when their rows are not printed at all)."""

    def __init__(self, enabled):
        self.enabled = enabled
        self.jax = self.interpax = self.torch = None
        if not enabled:
            return
        try:
            import interpax
            import jax

            self.jax, self.interpax = jax, interpax
        except ImportError:
            pass
        try:
            import torch

            self.torch = torch
        except ImportError:
            pass

    def interpax_route(self):
        if self.interpax is None:
            return "interpax `CubicSpline`, jit"
        return (f"interpax {self.interpax.__version__} `CubicSpline`, jit "
                f"(jax {self.jax.__version__})")

    def torch_route(self):
        version = "" if self.torch is None else f" {self.torch.__version__.split('+')[0]}"
        return f"torch{version} (batched Thomas)"


def peer_time(f, runs):
    """A peer's median time, or what stopped it (a row that says so)."""
    try:
        return median_time(f, runs, warm_up=True)
    except Exception as e:  # noqa: BLE001 - any failure of a peer is its row's content
        return f"failed: {type(e).__name__}: {str(e).splitlines()[0][:80]}"


def interpax_shared(peers, x, y, t, dtype, runs):
    """interpax's CubicSpline over the whole batch in one call: y (n, B, D) along axis 0."""
    if peers.interpax is None:
        return NOT_INSTALLED
    # With x64 enabled interpax computes in f64 whatever its inputs: f32 runs without it.
    peers.jax.config.update("jax_enable_x64", dtype == "float64")
    jnp = peers.jax.numpy
    f = peers.jax.jit(lambda x, y, t: peers.interpax.CubicSpline(
        x, y, axis=0, bc_type="natural", check=False)(t))
    args = [jnp.asarray(a, dtype=dtype) for a in (x, y, t)]
    return peer_time(lambda: f(*args).block_until_ready(), runs)


def interpax_own(peers, x, y, t, runs):
    """interpax's CubicSpline on each spline's own knots: jit(vmap) over the batch, f64."""
    if peers.interpax is None:
        return NOT_INSTALLED
    peers.jax.config.update("jax_enable_x64", True)
    jnp = peers.jax.numpy
    one = lambda x, y, t: peers.interpax.CubicSpline(  # noqa: E731
        x, y, axis=0, bc_type="natural", check=False)(t)
    f = peers.jax.jit(peers.jax.vmap(one))
    args = [jnp.asarray(a, dtype=jnp.float64) for a in (x, y, t)]
    return peer_time(lambda: f(*args).block_until_ready(), runs)


def torch_natural(torch, x, y, t):
    """A batched natural cubic spline in PyTorch (one x for all, y of shape (n, ...)):
    second derivatives by the Thomas algorithm over the n rows, each step a tensor op over
    every spline at once, then evaluated at t. Returns (len(t), ...)."""
    n = x.shape[0]
    h = (x[1:] - x[:-1]).reshape((-1,) + (1,) * (y.dim() - 1))
    delta = (y[1:] - y[:-1]) / h
    rhs = 6 * (delta[1:] - delta[:-1])
    diag = 2 * (h[:-1] + h[1:])
    c = torch.empty_like(diag)
    d = torch.empty_like(rhs)
    c[0], d[0] = h[1] / diag[0], rhs[0] / diag[0]
    for i in range(1, n - 2):
        w = diag[i] - h[i] * c[i - 1]
        c[i] = h[i + 1] / w
        d[i] = (rhs[i] - h[i] * d[i - 1]) / w
    m = torch.zeros_like(y)
    m[n - 2] = d[n - 3]
    for i in range(n - 4, -1, -1):
        m[i + 1] = d[i] - c[i] * m[i + 2]
    k = torch.clamp(torch.searchsorted(x, t, right=True) - 1, 0, n - 2)
    shape = (-1,) + (1,) * (y.dim() - 1)
    hk = h[k]
    a = ((x[k + 1] - t) / hk.reshape(-1)).reshape(shape)
    b = 1 - a
    return (a * y[k] + b * y[k + 1]
            + ((a ** 3 - a) * m[k] + (b ** 3 - b) * m[k + 1]) * hk * hk / 6)


def torch_shared(peers, x, y, t, dtype, runs):
    if peers.torch is None:
        return NOT_INSTALLED
    torch = peers.torch
    dtype = {"float32": torch.float32, "float64": torch.float64}[dtype]
    tx, ty, tt = (torch.as_tensor(a, dtype=dtype) for a in (x, y, t))
    return peer_time(lambda: torch_natural(torch, tx, ty, tt), runs)


def library_figures(binary, splines, runs):
    """`hermite bench --json --backend cpu` on a batch of the same shape: the library's
    solve into fresh memory, its run end to end (solve + evaluate into touched memory) and
    its evaluation into fresh memory, in seconds; NOT_INSTALLED without the command."""
    if not binary:
        return dict.fromkeys(("solve_fresh", "end_to_end", "evaluate_fresh"), NOT_INSTALLED)
    out = subprocess.run(
        [binary, "bench", "--json", "--backend", "cpu", "--splines", str(splines),
         "--runs", str(runs), "--quiet"],
        check=True, capture_output=True, text=True).stdout
    f = next(j for j in map(json.loads, filter(str.strip, out.splitlines()))
             if j.get("backend") == "cpu")
    return {
        "solve_fresh": f["solve_fresh_memory_s"],
        "end_to_end": f["end_to_end_s"],
        "evaluate_fresh": f["samples"] / f["fresh_memory_samples_per_s"],
    }


def benchmark_batch(runs, scale, peers, binary):
    """100 000 natural 2-D splines x 16 points x 32 samples a segment (481 a spline)."""
    b, n, per = 100_000 // scale, 16, 32
    rng = np.random.default_rng(0)
    y = rng.uniform(-1, 1, (b, n, 2))
    x = np.arange(n, dtype=float)
    t = np.concatenate([np.repeat(x[:-1], per) + np.tile(np.arange(per) / per, n - 1), x[-1:]])
    points = y.reshape(-1, 2)
    offsets = np.arange(b, dtype=np.uint64) * n
    xb = np.broadcast_to(x, (b, n))
    yn = y.transpose(1, 0, 2)  # (n, B, 2): the peers' one call along axis 0
    lib = library_figures(binary, b, runs)
    build = median_time(lambda: hermite.Curves(points, offsets), runs)
    sample = median_time(lambda: hermite.Curves(points, offsets).sample(per, backend="cpu"), runs)
    f32 = median_time(lambda: hermite.CubicSpline(
        xb, y, axis=1, bc_type="natural", dtype=np.float32)(t), runs)
    f64 = median_time(lambda: hermite.CubicSpline(xb, y, axis=1, bc_type="natural")(t), runs)
    scipy_f64 = median_time(lambda: si.CubicSpline(x, yn, bc_type="natural")(t), runs)
    job = f"{b} natural 2-D splines x {n} points x {per} samples a segment"
    rows = [
        (f"{job}, f64 drop-in `CubicSpline`", f64, {
            "SciPy": scipy_f64,
            "interpax": interpax_shared(peers, x, yn, t, "float64", runs),
            "torch": torch_shared(peers, x, yn, t, "float64", runs)}),
        ("same, float32: `Curves(points, offsets).sample(32)`", sample, {
            "SciPy": scipy_f64,
            "interpax": interpax_shared(peers, x, yn, t, "float32", runs),
            "torch": torch_shared(peers, x, yn, t, "float32", runs)}),
        ("same, float32: `CubicSpline(..., dtype=float32)`", f32, {"SciPy": scipy_f64}),
    ]
    library = [
        ("`Curves(points, offsets)` / the library's solve into fresh memory", build,
         lib["solve_fresh"], 1.5),
        ("`Curves(...).sample(32)` / the library end to end", sample, lib["end_to_end"], 2.0),
        ("`CubicSpline(..., dtype=float32)(t)` / the library end to end", f32,
         lib["end_to_end"], 2.0),
        ("`Curves(...).sample(32)` / the library's solve + evaluation into fresh memory",
         sample, lib["solve_fresh"] + lib["evaluate_fresh"]
         if isinstance(lib["solve_fresh"], float) else NOT_INSTALLED, None),
    ]
    return rows, library


def own_x(runs, scale, peers):
    """scipy#23441: 1 000 000 natural splines of 4 points, each with its own x, each
    evaluated at 10 points of its own."""
    b = 1_000_000 // scale
    rng = np.random.default_rng(1)
    x = np.cumsum(rng.uniform(0.1, 1, (b, 4)), axis=1)
    y = rng.uniform(-1, 1, (b, 4))
    t = rng.uniform(x[:, :1], x[:, -1:], (b, 10))
    ours = median_time(lambda: hermite.CubicSpline(x, y, axis=1, bc_type="natural")(t), runs)
    loop = min(2_000, b)

    def scipy_loop():
        for i in range(loop):
            si.CubicSpline(x[i], y[i], bc_type="natural")(t[i])

    scaled = median_time(scipy_loop, max(1, runs // 2)) * b / loop
    return [(f"{b} 4-point splines, own x, 10 own points each (scipy#23441)", ours, {
        "SciPy": (scaled, f"loop, scaled from {loop}"),
        "interpax": (interpax_own(peers, x, y, t, runs), "jit(vmap), f64"),
    })]


def shared_x_wide_y(runs, scale):
    """cupy#8292: x of 2 048 points shared, y (2048, 8192) along axis 0, 4 096 points."""
    k = 8192 // scale
    rng = np.random.default_rng(2)
    x = np.cumsum(rng.uniform(0.1, 1, 2048))
    y = rng.uniform(-1, 1, (2048, k))
    t = rng.uniform(x[0], x[-1], 4096)
    ours = median_time(lambda: hermite.CubicSpline(x, y)(t), runs)
    theirs = median_time(lambda: si.CubicSpline(x, y)(t), runs)
    return [(f"x (2048,) shared, y (2048, {k}), 4 096 points (cupy#8292)", ours,
             {"SciPy": theirs})]


def small(runs):
    """One small spline: 5 points, 100 evaluation points, construction plus call."""
    x = np.arange(5.0)
    y = np.array([0.0, 2.0, 3.0, 3.0, 0.0])
    t = np.linspace(0, 4, 100)
    reps = 2000

    def many(cls):
        def go():
            for _ in range(reps):
                cls(x, y)(t)
        return go

    ours = median_time(many(hermite.CubicSpline), runs) / reps
    theirs = median_time(many(si.CubicSpline), runs) / reps
    return [("one 5-point spline, construction + 100-point call", ours, {"SciPy": theirs})]


def seconds(s):
    return f"{s:.3f} s" if s >= 0.1 else f"{s * 1e3:.3g} ms"


def cell(value, ours):
    """A peer's cell: its time and its time over hermite's, or what stopped it."""
    note = None
    if isinstance(value, tuple):
        value, note = value
    if not isinstance(value, float):
        return value
    text = f"{seconds(value)}, {value / ours:.1f}x"
    return f"{text} ({note})" if note else text


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--quick", action="store_true", help="every job ten times smaller")
    parser.add_argument("--no-peers", action="store_true",
                        help="leave out the optional peers (interpax, torch): SciPy only")
    parser.add_argument("--hermite-bin", default=os.environ.get("HERMITE_BIN")
                        or shutil.which("hermite"),
                        help="the command, for the library's own figures")
    out = parser.add_mutually_exclusive_group()
    out.add_argument("--markdown", action="store_true", help="the tables as Markdown")
    out.add_argument("--json", action="store_true", help="one JSON object per row")
    args = parser.parse_args()
    scale = 10 if args.quick else 1
    peers = Peers(not args.no_peers)
    columns = ["SciPy"] + (["interpax", "torch"] if peers.enabled else [])
    batch, library = benchmark_batch(args.runs, scale, peers, args.hermite_bin)
    jobs = batch + own_x(args.runs, scale, peers) + shared_x_wide_y(args.runs, scale) \
        + small(args.runs)
    caption = (f"host: {host()}; medians of {args.runs} runs, fresh outputs, hermite's CPU "
               f"backend; a ratio is the other's time over hermite's (float32 rows against "
               f"SciPy's f64)")
    if args.json:
        for job, ours, peer_cells in jobs:
            for name, value in [("hermite", ours)] + list(peer_cells.items()):
                value = value[0] if isinstance(value, tuple) else value
                print(json.dumps({"job": job, "row": name,
                                  "seconds": value if isinstance(value, float) else None,
                                  "status": None if isinstance(value, float) else value}))
        for name, python, lib, _ in library:
            for row, value in (("python", python), ("library", lib)):
                print(json.dumps({"job": name, "row": row,
                                  "seconds": value if isinstance(value, float) else None,
                                  "status": None if isinstance(value, float) else value}))
        return
    names = {"SciPy": f"SciPy {scipy.__version__}", "interpax": peers.interpax_route(),
             "torch": peers.torch_route()}
    if args.markdown:
        print(caption + ":\n")
        print("| job | hermite | " + " | ".join(names[c] for c in columns) + " |")
        print("|---" * (2 + len(columns)) + "|")
        for job, ours, peer_cells in jobs:
            cells = [cell(peer_cells[c], ours) if c in peer_cells else "" for c in columns]
            print(f"| {job} | {seconds(ours)} | " + " | ".join(cells) + " |")
        print("\nThe Python package against the library it wraps (`hermite bench --json "
              "--backend cpu`, the same batch's shape, in the same run):\n")
        print("| Python | Python's time | the library's | ratio | target |")
        print("|---|---|---|---|---|")
        for name, python, lib, target in library:
            ratio = f"{python / lib:.2f}x" if isinstance(lib, float) else ""
            lib = seconds(lib) if isinstance(lib, float) else lib
            print(f"| {name} | {seconds(python)} | {lib} | {ratio} | "
                  f"{f'<= {target}x' if target else ''} |")
        return
    print(caption)
    for job, ours, peer_cells in jobs:
        print(f"\n{job}")
        print(f"  {'hermite':<48} {seconds(ours)}")
        for c in columns:
            if c in peer_cells:
                print(f"  {names[c]:<48} {cell(peer_cells[c], ours)}")
    print("\nthe Python package against the library (hermite bench --json --backend cpu)")
    for name, python, lib, target in library:
        shown = f"{seconds(lib)}, {python / lib:.2f}x" if isinstance(lib, float) else lib
        print(f"  {name}: {seconds(python)} against {shown}"
              + (f" (target <= {target}x)" if target else ""))


if __name__ == "__main__":
    main()
