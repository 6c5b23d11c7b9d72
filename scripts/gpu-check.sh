#!/bin/bash
# One pass of hermite on a hardware GPU, for a machine that has one: the adapter, correctness at
# scale, both kernel shapes, sampling within a tolerance and at given parameters against the
# uniform path (the ratios the tessellation targets are set in), and drawing against
# tiny-skia (the rendering targets). About 7 minutes on one H100 with 16 cores.
#
#   scripts/gpu-check.sh HERMITE_BINARY RESULTS_DIR [AT_BENCH_BINARY]
#
# HERMITE_BINARY: `cargo build --release` (target/release/hermite). AT_BENCH_BINARY, if
# given: `cargo bench --bench at --no-run` prints its path (target/release/deps/at-*).
# Everything goes into two files, RESULTS_DIR/log.txt (each step's command, exit status and
# output) and RESULTS_DIR/results.jsonl (the JSON lines of the reports), so that it comes
# back whole from a machine that returns few files. QUICK=1 shrinks every batch, for a dry
# run on lavapipe. Each step has its own timeout. Vulkan's loader must be installed
# (libvulkan1); VK_DRIVER_FILES is pointed at NVIDIA's driver when it is present.
set -u
B=$1
R=${2:-gpu-check-results}
AT=${3:-}
mkdir -p "$R"
: >"$R/log.txt"
: >"$R/results.jsonl"
icd=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
[ -e "$icd" ] && export VK_DRIVER_FILES=$icd
export XDG_RUNTIME_DIR=/tmp/xdg-gpu-check
mkdir -p -m 700 "$XDG_RUNTIME_DIR"
if [ "${QUICK:-0}" = 1 ]; then big=3000 batch=2000 draw=200 runs=1; else big=1000000 batch=100000 draw=20000 runs=5; fi

# step NAME SECONDS COMMAND...: runs it under a timeout, logs it, keeps its JSON lines.
step() {
  local name=$1 secs=$2
  shift 2
  local out
  echo "== $name: $*" | tee -a "$R/log.txt"
  out=$(timeout "$secs" "$@" 2>&1)
  local rc=$?
  echo "$out" >>"$R/log.txt"
  echo "   exit $rc" | tee -a "$R/log.txt"
  echo "$out" | grep '^{' | sed "s/^{/{\"step\":\"$name\",/" >>"$R/results.jsonl"
  echo "$out" | grep -v '^{' | tail -4
}

{
  nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv 2>&1
  echo "cores: $(nproc)"
  grep -m1 "model name" /proc/cpuinfo
} | tee -a "$R/log.txt"
step info 30 "$B" info --json
step check 180 "$B" check --splines "$big" --json
step check-tolerance 120 "$B" check --splines "$batch" --tolerance 1e-3 --json
for k in tiles lanes; do
  step "bench-$k" 120 env HERMITE_KERNEL=$k "$B" bench --backend gpu --splines "$big" --runs "$runs" --json
done
step bench-cpu 90 "$B" bench --backend cpu --splines "$big" --runs 3 --json
# Tolerance: each backend's points/s against its own --samples 32 (fraction_of_uniform).
step tolerance-tiles 150 env HERMITE_KERNEL=tiles "$B" bench --tolerance 1e-3 --splines "$batch" --runs "$runs" --json
step tolerance-lanes 150 env HERMITE_KERNEL=lanes "$B" bench --tolerance 1e-3 --backend gpu --splines "$batch" --runs "$runs" --json
# At given parameters against --samples 32, both kernel shapes (text only).
if [ -n "$AT" ]; then
  for k in tiles lanes; do
    step "at-$k" 120 env HERMITE_KERNEL=$k "$AT" --bench
  done
fi
# Drawing: a batch tiny-skia draws in seconds, three runs; then the full batch, once.
step render 180 "$B" bench --render --splines "$draw" --runs 3 --json
step render-full 240 "$B" bench --render --splines "$batch" --runs 1 --json
step sweep 150 "$B" bench --sweep --backend gpu --runs 3 --json
echo "done: $R/log.txt, $R/results.jsonl" | tee -a "$R/log.txt"
