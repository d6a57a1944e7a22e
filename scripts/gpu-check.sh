#!/usr/bin/env bash
# The prepared GPU check, for a machine with a real GPU (one short call, < 6 minutes):
# builds release, runs the GPU agreement tests (a missing adapter fails), then times
# the bake of a shipped probe on both backends. Prints the adapter, the agreement table
# and the per-stage times; writes them to ${OUT:-out/gpu-check}/.
set -euo pipefail
cd "$(dirname "$0")/.."
out="${OUT:-out/gpu-check}"
mkdir -p "$out"
export IBLBAKE_REQUIRE_GPU=1
nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv 2>/dev/null | tee "$out/card.txt" || true
cargo build --release --locked 2>&1 | tail -1
cargo test --release --locked --test integration gpu -- --nocapture 2>&1 | tee "$out/agreement.txt" | grep -E "adapter|\||test result"
probe=testdata/blender_sunset.hdr
for backend in cpu gpu; do
  for run in 1 2 3; do
    target/release/iblbake bake "$probe" -o "$out/bake-$backend" --backend "$backend" --json > "$out/$backend-$run.json"
  done
  python3 - "$out" "$backend" <<'PY'
import json, sys, statistics
out, backend = sys.argv[1], sys.argv[2]
runs = [json.load(open(f"{out}/{backend}-{k}.json")) for k in (1, 2, 3)]
stages = {}
for r in runs:
    for name, s in r["stage_seconds"]:
        stages.setdefault(name, []).append(s)
print(f"{backend}: {runs[0].get('backend')}")
for name, v in stages.items():
    print(f"  {name:55s} median {statistics.median(v):.4f} s")
print(f"  total (sum of stages)                                   median {statistics.median([sum(s for _, s in r['stage_seconds']) for r in runs]):.4f} s")
PY
done | tee "$out/timings.txt"
