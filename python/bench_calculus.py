"""Batched calculus against a SciPy loop, on scipy#23441's shape: B splines of 4 points,
each on its own knots. Per spline: ``integrate`` over its own [a, b], ``roots()``, and
``derivative()(t)`` at 10 of its own points. SciPy's loop is timed on ``--loop`` splines
and scaled to B; hermite's on all B in one call each (roots as the ragged pair). Medians
of ``--runs``, side by side in one run.

    python python/bench_calculus.py [--splines 1000000] [--loop 2000] [--runs 3]
"""

import argparse

import numpy as np
import scipy
import scipy.interpolate as si

# bench.py takes this folder (hermite's sources, without the extension) off the path before
# importing hermite, so that the installed package is the one timed; its timer and host line
# serve both benchmarks.
from bench import host, median_time

import hermite


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--splines", type=int, default=1_000_000)
    ap.add_argument("--loop", type=int, default=2000)
    ap.add_argument("--runs", type=int, default=3)
    args = ap.parse_args()
    B, L = args.splines, min(args.loop, args.splines)
    rng = np.random.default_rng(0)
    x = np.cumsum(rng.uniform(0.5, 1.5, (B, 4)), axis=1)
    y = rng.standard_normal((B, 4))
    a = x[:, 0] + rng.uniform(0, 1, B)
    b = x[:, -1] - rng.uniform(0, 1, B)
    t = x[:, :1] + (x[:, -1:] - x[:, :1]) * rng.uniform(0, 1, (B, 10))

    s = hermite.CubicSpline(x, y, axis=1)
    refs = [si.CubicSpline(x[i], y[i]) for i in range(L)]
    # The results agree before anything is timed.
    small = hermite.CubicSpline(x[:L], y[:L], axis=1)
    want = np.array([r.integrate(a[i], b[i]) for i, r in enumerate(refs)])
    assert np.allclose(small.integrate(a[:L], b[:L]), want, rtol=1e-12, atol=1e-12)

    rows = []

    def loop(f):
        return median_time(lambda: [f(i, r) for i, r in enumerate(refs)], args.runs) * B / L

    cases = [
        ("integrate(a, b)", lambda: s.integrate(a, b),
         lambda i, r: r.integrate(a[i], b[i])),
        ("roots()", lambda: s.roots(ragged=True), lambda i, r: r.roots()),
        ("derivative()(t), 10 each", lambda: s.derivative()(t),
         lambda i, r: r.derivative()(t[i])),
    ]
    for name, ours, theirs in cases:
        ours()  # warm
        h = median_time(ours, args.runs)
        sp = loop(theirs)
        rows.append((name, h, sp))
    print(f"{B} splines of 4 points, own knots; SciPy {scipy.__version__} loop timed on {L} "
          f"and scaled; medians of {args.runs}; host: {host()}")
    print(f"{'operation':28} {'hermite s':>10} {'SciPy loop s':>13} {'ratio':>8}")
    for name, h, sp in rows:
        print(f"{name:28} {h:10.3f} {sp:13.2f} {sp / h:7.0f}x")


if __name__ == "__main__":
    main()
