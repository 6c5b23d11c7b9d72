"""SciPy's CubicSpline on hermite bench's default batch, for side-by-side comparison.

100 000 natural splines x 16 points, 2-D, uniform knots; 32 samples per segment.
SciPy takes the whole batch in one call (y of shape (16, 100000, 2), axis=0), its fastest
form. Prints medians of several runs.
Run: python3 scripts/bench_scipy.py [runs] [--splines N] [--json] (--json: one JSON line).
"""
import argparse
import json
import time

import numpy as np
import scipy
from scipy.interpolate import CubicSpline

parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
parser.add_argument("runs", type=int, nargs="?", default=5)
parser.add_argument("--splines", type=int, default=100_000)
parser.add_argument("--json", action="store_true")
args = parser.parse_args()
SPLINES, POINTS, SAMPLES, DIM = args.splines, 16, 32, 2
runs = args.runs
rng = np.random.default_rng(1)
x = np.arange(POINTS, dtype=float)
y = rng.uniform(-1, 1, size=(POINTS, SPLINES, DIM))
xs = np.concatenate([np.arange((POINTS - 1) * SAMPLES) / SAMPLES, [POINTS - 1.0]])


def median(f):
    times = []
    for _ in range(runs):
        t = time.perf_counter()
        f()
        times.append(time.perf_counter() - t)
    return sorted(times)[len(times) // 2]


build = median(lambda: CubicSpline(x, y, axis=0, bc_type="natural"))
spline = CubicSpline(x, y, axis=0, bc_type="natural")
evaluate = median(lambda: spline(xs))
samples = len(xs) * SPLINES
if args.json:
    print(json.dumps({"scipy_version": scipy.__version__, "numpy_version": np.__version__,
                      "splines": SPLINES, "runs": runs, "construction_s": build,
                      "evaluation_s": evaluate, "knots_per_s": SPLINES * POINTS / build,
                      "samples_per_s": samples / (build + evaluate)}))
    raise SystemExit
print(f"scipy {scipy.__version__}, numpy {np.__version__}")
print(f"construction: {build * 1e3:.1f} ms, {SPLINES * POINTS / build / 1e6:.1f} M knots/s")
print(f"evaluation:   {evaluate * 1e3:.1f} ms, {samples / evaluate / 1e6:.1f} M samples/s (f64)")
print(f"both:         {samples / (build + evaluate) / 1e6:.1f} M samples/s")
