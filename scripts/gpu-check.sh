#!/usr/bin/env bash
# The prepared GPU check, for a machine with a real GPU (one call, well under 10 minutes):
# builds release, runs the GPU agreement tests (a missing adapter fails), times the
# bake of a shipped probe on both backends, and benches the 2048x1024 target bake per
# stage on both backends side by side (iblbake bench --quick: the presets on the CPU,
# the default on the GPU, with their errors), so one run answers "how far from 20 ms".
# Prints the adapter, the agreement table and the per-stage times; writes them to
# ${OUT:-out/gpu-check}/.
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
# The 2048x1024 target (the probe nearest-upsampled: same radiance, same reference),
# per stage, CPU presets and the GPU side by side, with every point's error.
timeout 420 target/release/iblbake bench "$probe" --quick --no-scaling --runs 3 -o "$out/bench" 2>&1 | tail -3
python3 - "$out/bench/raw.csv" <<'PY' | tee "$out/target-2048.txt"
import csv, sys
rows = [r for r in csv.DictReader(open(sys.argv[1])) if r["width"] == "2048"]
stages = [c for c in rows[0] if c.endswith("_s") and c != "total_s"] if rows else []
print("2048x1024 probe, 256 cube (median of 3 whole bakes, seconds; target 0.020 s on a GPU)")
print("| backend | point | total | " + " | ".join(s[:-2] for s in stages) + " |")
for r in rows:
    print(f"| {r['backend']} | {r['point']} | {float(r['total_s']):.4f} | " + " | ".join(r[s] or "-" for s in stages) + " |")
PY
