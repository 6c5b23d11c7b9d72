#!/usr/bin/env bash
# Instructions per sample of the eval.wgsl kernels on lavapipe, counted by valgrind
# (callgrind counts every guest instruction, the JIT's included: no hardware counters
# needed). benches/instructions.rs dispatches a kernel REPS times over a batch and REPS
# times over its first half; callgrind dumps once per phase, and
#   (whole − half) / (REPS · (whole's samples − half's samples))
# is a sample's cost with the fixed costs of a dispatch cancelled. Prints one line per
# (kernel, S): that number, and how it splits between the JIT's code (anonymous memory),
# the driver (libvulkan_lvp) and everything else.
#
# scripts/instructions.sh [ENTRIES [SAMPLES [SPLINES [REPS [DIM]]]]]
#   e.g. scripts/instructions.sh "eval eval_lanes" "32 16"
# Environment: CARGO_TARGET_DIR as for cargo; INSTRUCTIONS_BIN, a built driver to count
# instead (an older build, to compare); LP_NATIVE_VECTOR_WIDTH=128 etc. pass through.
#
# Under valgrind LLVM would see the CPU valgrind emulates (haswell), not the host's; but
# llvmpipe keeps compiled shaders in Mesa's disk cache, whose key names neither the CPU nor
# LP_NATIVE_VECTOR_WIDTH. So each (kernel, S) runs natively first into a cache of this
# run's own, and the counted run loads the host's code from it (the setup dump shows it:
# no LLVM compilation). The shared ~/.cache is left alone.
set -euo pipefail
cd "$(dirname "$0")/.."
entries=${1:-eval store_only eval_lanes store_only_lanes}
per=${2:-32 16}
splines=${3:-1024}
reps=${4:-2}
dim=${5:-2}
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-/tmp/xdg}
mkdir -p "$XDG_RUNTIME_DIR"
bin=${INSTRUCTIONS_BIN:-$(cargo bench --bench instructions --no-run --message-format=json 2>/dev/null |
  python3 -c 'import json,sys
for l in sys.stdin:
    m = json.loads(l)
    if m.get("reason") == "compiler-artifact" and m["target"]["name"] == "instructions" and m.get("executable"):
        print(m["executable"])')}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
export MESA_SHADER_CACHE_DIR=$out/cache
unset MESA_SHADER_CACHE_DISABLE
for e in $entries; do
  for s in $per; do
    "$bin" "$e" "$s" 64 1 "$dim" >/dev/null 2>&1
    valgrind --tool=callgrind --smc-check=all --dump-after='*instructions_mark*' \
      --callgrind-out-file="$out/$e.$s" "$bin" "$e" "$s" "$splines" "$reps" "$dim" \
      >/dev/null 2>"$out/$e.$s.log" || { cat "$out/$e.$s.log"; exit 1; }
    grep -m1 -o 'llvmpipe[^)]*)' "$out/$e.$s.log" | sed 's/^/# /'
    python3 - "$out/$e.$s" "$e" "$s" "$splines" "$reps" <<'PY'
import re, sys
prefix, entry, per, splines, reps = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), int(sys.argv[5])

def by_object(path):
    """Self cost (Ir) per object in one callgrind dump."""
    names, cost, ob, skip = {}, {}, "?", False
    for line in open(path):
        m = re.match(r"(c?ob)=\((\d+)\)(?: (.*))?", line)
        if m:
            if m.group(3):
                names[m.group(2)] = m.group(3).strip()
            if m.group(1) == "ob":
                ob = names[m.group(2)]
            continue
        if line.startswith("calls="):
            skip = True  # the next cost line is a call's inclusive cost
            continue
        if line[:1].isdigit() or line[:1] in "+-*":
            parts = line.split()
            if skip:
                skip = False
            elif len(parts) >= 2:
                cost[ob] = cost.get(ob, 0) + int(parts[1])
    return cost

# Dumps: .1 setup and warm-up, .2 the whole batch, .3 its half.
setup = sum(by_object(prefix + ".1").values())
whole, half = by_object(prefix + ".2"), by_object(prefix + ".3")
samples = lambda n: n * (15 * per + 1)
d = reps * (samples(splines) - samples(splines // 2))
diff = {k: whole.get(k, 0) - half.get(k, 0) for k in set(whole) | set(half)}
jit = sum(v for k, v in diff.items() if k == "???")
lvp = sum(v for k, v in diff.items() if "lvp" in k)
total = sum(diff.values())
print(f"{entry:17} S={per:<3} {total / d:7.2f} instructions/sample "
      f"(JIT {jit / d:.2f}, lvp {lvp / d:.2f}, other {(total - jit - lvp) / d:.2f}; "
      f"setup {setup / 1e6:.0f} M)")
PY
  done
done
