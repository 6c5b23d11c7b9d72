"""python/bench.py --quick runs to the end and every row it prints is a time or says that
its peer is not installed (no timing is asserted: it is a benchmark, not a test)."""

import json
import math
import subprocess
import sys
from pathlib import Path

BENCH = Path(__file__).resolve().parents[1] / "bench.py"


def test_quick_bench_rows_are_times_or_not_installed():
    out = subprocess.run(
        [sys.executable, str(BENCH), "--quick", "--no-peers", "--runs", "1", "--json",
         "--hermite-bin", ""],
        check=True, capture_output=True, text=True, timeout=600).stdout
    rows = [json.loads(line) for line in out.splitlines()]
    assert {r["row"] for r in rows} >= {"hermite", "SciPy", "python", "library"}
    for r in rows:
        if r["seconds"] is None:
            assert r["status"] == "not installed", r
        else:
            assert isinstance(r["seconds"], float) and math.isfinite(r["seconds"]), r
            assert r["seconds"] > 0, r
    # Without the command, the library's figures are the rows that say so.
    assert all(r["status"] == "not installed" for r in rows if r["row"] == "library")
