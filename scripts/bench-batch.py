#!/usr/bin/env python3
"""Batch throughput: N probes baked by `iblbake batch` with -j 1 and -j 2 (wall time,
median of --runs), and the cost of an up-to-date re-run against a full bake, per job.

    cargo build --release
    python3 scripts/bench-batch.py [--runs 3] [--copies 2] [-o docs/bench/DATE-2cpu-x86_64-batch]

Works in a scratch folder (target/bench-batch), with the LUT cache warmed first (as a
library's second bake sees it). Writes summary.md (and raw.json) into the report folder.
"""

import argparse
import datetime
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PROBES = ["blender_studio.exr", "blender_sunset.hdr", "pmndrs_apartment.exr"]


def run(exe, work, args, env):
    t0 = time.perf_counter()
    p = subprocess.run([str(exe), "batch", "jobs.toml", "--json", *args], cwd=work, env=env,
                       capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        sys.exit(f"bench-batch: {' '.join(args)} failed: {p.stderr}")
    recs = [json.loads(line) for line in p.stdout.splitlines()]
    return wall, recs


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--fresh-runs", type=int, default=5, help="runs of the up-to-date case")
    ap.add_argument("--copies", type=int, default=2, help="copies of each testdata probe")
    ap.add_argument("-o", "--output", type=Path)
    ap.add_argument("--exe", type=Path, default=ROOT / "target/release/iblbake")
    a = ap.parse_args()
    cores = os.cpu_count()
    date = datetime.date.today().isoformat()
    out = a.output or ROOT / f"docs/bench/{date}-{cores}cpu-{platform.machine()}-batch"
    work = ROOT / "target/bench-batch"
    shutil.rmtree(work, ignore_errors=True)
    (work / "probes").mkdir(parents=True)
    (work / "out").mkdir()
    for name in PROBES:
        stem, ext = os.path.splitext(name)
        for c in range(a.copies):
            shutil.copy(ROOT / "testdata" / name, work / "probes" / f"{stem}-{c}{ext}")
    n = len(PROBES) * a.copies
    (work / "jobs.toml").write_text(
        "# Default bake settings (size 256, 5 mips, irradiance 32, every output).\n"
        "[[job]]\nprobe = \"probes/*\"\noutput = \"out/{stem}\"\n")
    env = dict(os.environ, IBLBAKE_CACHE_DIR=str(work / "lut-cache"))
    # Warm-up: fills the LUT cache and the page cache.
    run(a.exe, work, ["--force", "-j", "2"], env)
    full = {1: [], 2: []}
    full_job_s = []
    for _ in range(a.runs):
        for j in (1, 2):
            wall, recs = run(a.exe, work, ["--force", "-j", str(j)], env)
            assert all(not r["up_to_date"] and r["error"] is None for r in recs)
            full[j].append(wall)
            if j == 1:
                full_job_s.append(statistics.mean(r["seconds"] for r in recs))
    fresh = {1: [], 2: []}
    fresh_job_s = []
    one = []
    for _ in range(a.fresh_runs):
        # One up-to-date job: the fixed cost of a run (process, jobs file, backend probe).
        wall, recs = run(a.exe, work, ["--only", "0"], env)
        assert recs[0]["up_to_date"]
        one.append(wall)
        for j in (1, 2):
            wall, recs = run(a.exe, work, ["-j", str(j)], env)
            assert all(r["up_to_date"] for r in recs)
            fresh[j].append(wall)
            if j == 1:
                fresh_job_s.append(statistics.mean(r["seconds"] for r in recs))
    med = statistics.median
    commit = subprocess.run(["git", "describe", "--always", "--dirty"], cwd=ROOT,
                            capture_output=True, text=True).stdout.strip()
    cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo")
                if l.startswith("model name")), "unknown CPU")
    raw = {"n": n, "full_wall": full, "fresh_wall": fresh, "fresh_one_job_wall": one,
           "full_job_seconds": full_job_s, "fresh_job_seconds": fresh_job_s}
    out.mkdir(parents=True, exist_ok=True)
    (out / "raw.json").write_text(json.dumps(raw, indent=1) + "\n")
    f1, f2 = med(full[1]), med(full[2])
    u1, u2 = med(fresh[1]), med(fresh[2])
    fj, uj = med(full_job_s), med(fresh_job_s)
    o1 = med(one)
    marginal = (u1 - o1) / (n - 1)
    cmd = " ".join(["python3", "scripts/bench-batch.py", *sys.argv[1:]])
    text = f"""# Batch throughput ({date})

Machine: {cores} cores ({cpu}), {platform.machine()}, release build, commit `{commit}`.
Shared and noisy: medians of {a.runs} runs (full bakes) and {a.fresh_runs} runs (up to
date), -j 1 and -j 2 interleaved, after one warm-up run that fills the LUT cache.

Command: `cargo build --release && {cmd}`

The library: the {len(PROBES)} probes of testdata/ ({', '.join(PROBES)}), {a.copies}
copies each, so N = {n} jobs, at the default settings (specular 256 with 5 mips,
irradiance 32, SH9, both LUTs from the cache, manifests), `--backend` auto (the CPU here).
Each run is `iblbake batch jobs.toml --json [-j J] [--force]` as a process, timed from
outside (so process start and the backend probe are in it); "per job" in the last rows
is the mean of the records' in-process `seconds`.

| case | -j 1 | -j 2 | speed-up |
|---|---|---|---|
| full bake of {n} probes (`--force`), wall | {f1:.2f} s | {f2:.2f} s | {f1 / f2:.2f}x |
| up-to-date re-run of {n} probes, wall | {u1:.3f} s | {u2:.3f} s | |
| up-to-date re-run of one job (`--only 0`), wall: the fixed cost of a run | {o1:.3f} s | | |

| per job (-j 1) | seconds | share of a full bake |
|---|---|---|
| full bake, whole run / N | {f1 / n:.3f} | 100 % |
| up-to-date re-run, whole run / N (the fixed cost shared by only {n} jobs) | {u1 / n:.4f} | {100 * u1 / f1:.2f} % |
| up-to-date re-run, each job beyond the first: (run of {n} - run of 1) / {n - 1} | {marginal:.4f} | {100 * marginal / (f1 / n):.2f} % |
| full bake, in-process job time | {fj:.3f} | 100 % |
| up-to-date skip, in-process job time (lock, hash the probe, hash the 9 files, touch the record) | {uj:.4f} | {100 * uj / fj:.2f} % |

Target: an up-to-date job under 2 % of a full bake.
"""
    (out / "summary.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
