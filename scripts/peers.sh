#!/usr/bin/env bash
# The README's two performance tables (the command's and Python's), every row measured in
# this one run on this host, printed as Markdown with the host and the date in each caption.
#
#   scripts/peers.sh            # the benchmark batch (100 000 splines); about 15 min on 2 cores
#   scripts/peers.sh --quick    # small batches, on what is already built (CI)
#
# Full: builds the release command and the benches, installs the Python package into
# $PEERS_VENV (default .venv, made with NumPy and SciPy when missing; jax, interpax and torch
# are timed where installed there), then runs `hermite bench` (CPU and GPU), SciPy
# (scripts/bench_scipy.py), `cargo bench --bench flatten` and `--bench lengths`,
# `hermite bench --render` and python/bench.py.
# --quick: HERMITE_BIN (default target/debug/hermite) and PEERS_PYTHON (default python3, with
# hermite installed) as they are, the benches built in the dev profile, tiny batches.
set -euo pipefail
cd "$(dirname "$0")/.."

quick=0
case "${1:-}" in
  --quick) quick=1 ;;
  "") ;;
  *) echo "usage: scripts/peers.sh [--quick]" >&2; exit 2 ;;
esac
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
export XDG_RUNTIME_DIR="${XDG_RUNTIME_DIR:-/tmp/hermite-xdg-$(id -u)}"
mkdir -p "$XDG_RUNTIME_DIR" && chmod 700 "$XDG_RUNTIME_DIR"

if (( quick )); then
  bin="${HERMITE_BIN:-target/debug/hermite}"
  py="${PEERS_PYTHON:-python3}"
  profile=(--profile dev)
  # The debug benches of flattening and arc length on fewer splines: they are the slowest.
  splines=2000 benched=200 runs=1 render=(--splines 200 --size 128x128 --runs 1)
  pyquick=(--quick --no-peers)
else
  cargo build --release --locked --quiet
  bin=target/release/hermite
  venv="${PEERS_VENV:-.venv}"
  [[ -x "$venv/bin/python" ]] || python3 -m venv "$venv"
  "$venv/bin/pip" install -q numpy scipy
  CARGO_TARGET_DIR="$PWD/target" "$venv/bin/pip" install -q ./python
  py="$venv/bin/python"
  profile=()
  splines=100000 benched=100000 runs=5 render=(--runs 3) pyquick=()
fi
export FLATTEN_SPLINES="$benched" LENGTHS_SPLINES="$benched"

step() { echo "peers: $*" >&2; }
step "hermite info, bench (CPU and GPU)"
"$bin" info --json > "$work/info.json"
"$bin" bench --json --quiet --splines "$splines" --runs "$runs" > "$work/bench.json"
step "SciPy on the same batch"
"$py" scripts/bench_scipy.py "$runs" --splines "$splines" --json > "$work/scipy.json"
step "cargo bench --bench flatten"
cargo bench --locked --quiet "${profile[@]}" --bench flatten > "$work/flatten.txt"
step "cargo bench --bench lengths"
cargo bench --locked --quiet "${profile[@]}" --bench lengths -- --test \
  > /dev/null 2> "$work/lengths.txt"
step "hermite bench --render"
# lavapipe on a loaded host can pass the command's wait bound: the row then says so.
"$bin" bench --render --json --quiet "${render[@]}" > "$work/render.json" \
  2> "$work/render.err" || { cat "$work/render.err" >&2; : > "$work/render.json"; }
step "python/bench.py"
"$py" python/bench.py --markdown --runs "$runs" --hermite-bin "$bin" "${pyquick[@]}" \
  > "$work/python.md"

python3 - "$work" "$quick" <<'EOF'
import datetime, json, re, sys
from pathlib import Path

work, quick = Path(sys.argv[1]), sys.argv[2] == "1"
lines = lambda name: [json.loads(l) for l in (work / name).read_text().splitlines()
                      if l.startswith("{")]
info = json.loads((work / "info.json").read_text())
h = info["host"]
family = f", family {h['cpu_family']} model {h['cpu_model']}" if h.get("cpu_family") else ""
date = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d")
host = f"{h['cpu']}{family}, {h['cores']} cores"
bench = {b["backend"]: b for b in lines("bench.json")}
cpu, gpu = bench["cpu"], bench.get("gpu")
scipy = lines("scipy.json")[0]
flat = {}
for r in lines("flatten.txt"):
    flat.setdefault(r["tolerance"], {})[r["method"]] = r
lengths = re.search(r"hermite ([\d.]+) s; kurbo arclen\(1e-9\) ([\d.]+) s, kurbo / hermite "
                    r"([\d.]+); kurbo arclen\(1e-12\) ([\d.]+) s, kurbo / hermite ([\d.]+)",
                    (work / "lengths.txt").read_text()).groups()
render = (lines("render.json") or [None])[0]

M = lambda v: f"{v / 1e9:.2f} G" if v >= 1e9 else f"{v / 1e6:.0f} M"
s = lambda v: f"{v:.3f} s" if v >= 0.1 else f"{v * 1e3:.1f} ms"
batch = f"{cpu['splines']:,} natural 2-D splines × {cpu['points']} points".replace(",", " ")
print(f"{batch}, one run of `scripts/peers.sh{' --quick' if quick else ''}` on {host}, "
      f"{date}; the GPU is {gpu['device'] if gpu else 'not measured (no adapter)'}. "
      "Medians of interleaved runs; a ratio is the peer's time over hermite's.\n")
print("| task | hermite | peer | reproduce |")
print("|---|---|---|---|")
print(f"| solve the slopes | {M(cpu['solve_knots_per_s'])} knots/s "
      f"({M(cpu['solve_fresh_memory_knots_per_s'])} into fresh memory) | SciPy "
      f"{scipy['scipy_version']} `CubicSpline`: {M(scipy['knots_per_s'])} knots/s "
      f"(**{cpu['solve_knots_per_s'] / scipy['knots_per_s']:.0f}×**) | `hermite bench`, "
      "`python3 scripts/bench_scipy.py` |")
lavapipe = f"; GPU {M(gpu['end_to_end_samples_per_s'])}" if gpu else ""
ratio_gpu = (f", {gpu['end_to_end_samples_per_s'] / scipy['samples_per_s']:.1f}× on the GPU"
             if gpu else "")
print(f"| solve + evaluate {cpu['samples'] / 1e6:.1f} M samples ({cpu['samples_per_segment']} "
      f"a segment) | CPU {M(cpu['end_to_end_samples_per_s'])} samples/s{lavapipe} | SciPy: "
      f"{M(scipy['samples_per_s'])} samples/s "
      f"(**{cpu['end_to_end_samples_per_s'] / scipy['samples_per_s']:.0f}×**{ratio_gpu}) "
      "| the same |")
ts = sorted(flat, reverse=True)
col = lambda method, key, fmt: " / ".join(fmt(flat[t][method][key]) for t in ts)
ratio = lambda other: " / ".join(
    f"{flat[t]['hermite']['seconds'] / flat[t][other]['seconds']:.2f}" for t in ts)
within = all(flat[t]["hermite"]["max_distance"] <= t for t in ts)
kurbo_over = max(flat[t]["kurbo"]["max_distance"] / t for t in ts)
print(f"| flatten within {' / '.join(f'{t:g}' for t in ts)} | "
      f"{col('hermite', 'points_per_segment', lambda v: f'{v:.2f}')} points a segment, "
      f"{'within T' if within else 'NOT within T'}, points kept; wall time "
      f"{ratio('lyon_geom, points kept')} × lyon_geom's keeping its points, "
      f"{ratio('lyon_geom')} × lyon_geom's into a reused buffer, {ratio('kurbo')} × kurbo's | "
      f"kurbo `flatten`: {col('kurbo', 'points_per_segment', lambda v: f'{v:.2f}')}, up to "
      f"{kurbo_over:.1f} T from the curve; lyon_geom: "
      f"{col('lyon_geom', 'points_per_segment', lambda v: f'{v:.2f}')}, within T | "
      "`cargo bench --bench flatten` |")
ours, k9, r9, k12, r12 = map(float, lengths)
print(f"| arc length of every spline, 1e-12 relative | {s(ours)} | kurbo `arclen`, rayon: "
      f"{s(k9)} at 1e-9 (**{r9:.2f}×**), {s(k12)} at 1e-12, the same accuracy "
      f"(**{r12:.2f}×**) | `cargo bench --bench lengths` |")
if render is None:
    failed = (work / "render.err").read_text().strip().splitlines()[-1:] or ["no output"]
    print(f"| draw | failed: {failed[0]} | | `hermite bench --render` |")
else:
    drawn = "" if render["splines"] == cpu["splines"] else f" ({render['splines']} splines)"
    print(f"| draw {render['width']}x{render['height']}, {render['line_width']:g} px strokes"
          f"{drawn} | `hermite render` end to end: {s(render['render_end_to_end_s'])} | "
          f"tiny-skia, rayon: {s(render['tiny_skia_s'])} "
          f"(**{render['tiny_skia_over_render_end_to_end']:.1f}×**) | "
          f"`hermite bench --render --runs {render['runs']}` |")
print()
print((work / "python.md").read_text().replace(
    "host: ", f"`python python/bench.py --runs {cpu['runs']}`, in the same run, {date}; host: ", 1),
    end="")
EOF
