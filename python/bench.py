"""hermite against its peers on the jobs of issue 23, side by side in one run.

    python python/bench.py [--runs 5] [--quick]

A benchmark, not a test: every figure is the median of --runs runs with fresh output
arrays, each job's peers timed in the same run on the same host (named in the first line).
Peers are imported when installed and skipped with a line when not
(``pip install jax interpax torch`` to include them). --quick shrinks every job tenfold.
"""

import argparse
import os
import platform
import statistics
import sys
import time
from pathlib import Path

# The installed package, not the source tree beside this file (which has no compiled part).
sys.path = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

import numpy as np
import scipy
import scipy.interpolate as si

import hermite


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


def median_time(f, runs):
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        f()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def optional(name):
    try:
        return __import__(name)
    except ImportError:
        print(f"  ({name} not installed: skipped; pip install {name} to include it)")
        return None


def report(job, rows):
    base = dict(rows).get("hermite") or rows[0][1]
    print(f"\n{job}")
    for name, seconds in rows:
        shown = f"{seconds:9.4f} s " if seconds >= 0.01 else f"{seconds * 1e3:9.4f} ms"
        print(f"  {name:<34} {shown}   {seconds / base:7.2f}x hermite's time")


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


def benchmark_batch(runs, scale):
    """100 000 natural 2-D splines x 16 points x 32 samples a segment (481 a spline)."""
    b, n, per = 100_000 // scale, 16, 32
    rng = np.random.default_rng(0)
    y = rng.uniform(-1, 1, (b, n, 2))
    x = np.arange(n, dtype=float)
    t = np.concatenate([np.repeat(x[:-1], per) + np.tile(np.arange(per) / per, n - 1), x[-1:]])
    points = y.reshape(-1, 2)
    offsets = np.arange(b, dtype=np.uint64) * n
    xb = np.broadcast_to(x, (b, n))
    rows32 = [
        ("hermite", median_time(lambda: hermite.Curves(points, offsets).sample(per, backend="cpu"), runs)),
        ("hermite.CubicSpline f32", median_time(
            lambda: hermite.CubicSpline(xb, y, axis=1, bc_type="natural", dtype=np.float32)(t), runs)),
    ]
    rows64 = [
        ("hermite", median_time(lambda: hermite.CubicSpline(xb, y, axis=1, bc_type="natural")(t), runs)),
        ("scipy CubicSpline (one call, shared x)", median_time(
            lambda: si.CubicSpline(x, y.transpose(1, 0, 2), bc_type="natural")(t), runs)),
    ]
    interpax = optional("interpax")
    if interpax is not None:
        import jax
        import jax.numpy as jnp

        for dtype, rows in ((jnp.float32, rows32), (jnp.float64, rows64)):
            if dtype == jnp.float64:
                jax.config.update("jax_enable_x64", True)
            yy = jnp.asarray(y.transpose(1, 0, 2), dtype=dtype)
            f = jax.jit(lambda yy: interpax.interp1d(jnp.asarray(t, dtype), jnp.asarray(x, dtype), yy,
                                                     method="cubic2"))
            f(yy).block_until_ready()
            rows.append((f"interpax {jnp.dtype(dtype).name} (jit)", median_time(lambda: f(yy).block_until_ready(), runs)))
    torch = optional("torch")
    if torch is not None:
        for dtype, rows in ((torch.float32, rows32), (torch.float64, rows64)):
            tx, ty, tt = (torch.as_tensor(a, dtype=dtype) for a in (x, y.transpose(1, 0, 2), t))
            rows.append((f"torch {str(dtype).split('.')[-1]} (batched natural spline)",
                         median_time(lambda: torch_natural(torch, tx, ty, tt), runs)))
    report(f"benchmark batch, float32: {b} natural 2-D splines x {n} points x {per} samples a segment", rows32)
    report("benchmark batch, float64 (the SciPy drop-in)", rows64)


def own_x(runs, scale):
    """scipy#23441: 1 000 000 natural splines of 4 points, each with its own x, each
    evaluated at 10 points of its own."""
    b = 1_000_000 // scale
    rng = np.random.default_rng(1)
    x = np.cumsum(rng.uniform(0.1, 1, (b, 4)), axis=1)
    y = rng.uniform(-1, 1, (b, 4))
    t = rng.uniform(x[:, :1], x[:, -1:], (b, 10))
    rows = [("hermite", median_time(lambda: hermite.CubicSpline(x, y, axis=1, bc_type="natural")(t), runs))]
    loop = min(2_000, b)

    def scipy_loop():
        for i in range(loop):
            si.CubicSpline(x[i], y[i], bc_type="natural")(t[i])

    rows.append((f"scipy loop (timed on {loop}, scaled)", median_time(scipy_loop, max(1, runs // 2)) * b / loop))
    interpax = optional("interpax")
    if interpax is not None:
        import jax
        import jax.numpy as jnp

        jax.config.update("jax_enable_x64", True)
        f = jax.jit(jax.vmap(lambda t, x, y: interpax.interp1d(t, x, y, method="cubic2")))
        args = [jnp.asarray(a) for a in (t, x, y)]
        f(*args).block_until_ready()
        rows.append(("interpax jit(vmap) f64", median_time(lambda: f(*args).block_until_ready(), runs)))
    report(f"scipy#23441: {b} natural splines of 4 points, each its own x, 10 own points each", rows)


def shared_x_wide_y(runs, scale):
    """cupy#8292: x of 2 048 points shared, y (2048, 8192) along axis 0, 4 096 points."""
    k = 8192 // scale
    rng = np.random.default_rng(2)
    x = np.cumsum(rng.uniform(0.1, 1, 2048))
    y = rng.uniform(-1, 1, (2048, k))
    t = rng.uniform(x[0], x[-1], 4096)
    rows = [
        ("hermite", median_time(lambda: hermite.CubicSpline(x, y)(t), runs)),
        ("scipy CubicSpline", median_time(lambda: si.CubicSpline(x, y)(t), runs)),
    ]
    report(f"cupy#8292: x (2048,) shared, y (2048, {k}), 4096 points", rows)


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

    rows = [
        ("hermite", median_time(many(hermite.CubicSpline), runs) / reps),
        ("scipy CubicSpline", median_time(many(si.CubicSpline), runs) / reps),
    ]
    report("one small spline: 5 points, 100 evaluation points, construction + call (per call)", rows)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--quick", action="store_true", help="every job ten times smaller")
    args = parser.parse_args()
    scale = 10 if args.quick else 1
    print(f"host: {host()}; medians of {args.runs} runs; hermite's CPU backend")
    benchmark_batch(args.runs, scale)
    own_x(args.runs, scale)
    shared_x_wide_y(args.runs, scale)
    small(args.runs)


if __name__ == "__main__":
    main()
