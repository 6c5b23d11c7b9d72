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
import time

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
        print(f"  {name:<34} {seconds:9.4f} s   {seconds / base:7.2f}x hermite's time")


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
        print("  (torch: no batched natural cubic spline in torch itself; not timed)")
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
