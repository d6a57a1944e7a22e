#!/usr/bin/env bash
# The test command (README): installs what the tests need on a fresh Debian machine of
# this kind, builds the official KTX validator once (cached under target/), runs the suite.
set -euo pipefail
cd "$(dirname "$0")/.."
need_apt=()
command -v cmake >/dev/null || need_apt+=(cmake)
command -v ninja >/dev/null || need_apt+=(ninja-build)
# The software Vulkan driver (lavapipe) the GPU tests run on when there is no GPU.
[ -e /usr/share/vulkan/icd.d/lvp_icd.x86_64.json ] || need_apt+=(mesa-vulkan-drivers libvulkan1)
# The one-node Slurm cluster of the batch round-trip test (scripts/slurm-cluster.sh).
{ [ -x /usr/sbin/slurmctld ] && [ -x /usr/sbin/slurmd ] && command -v sbatch >/dev/null; } || need_apt+=(slurm-wlm)
{ [ -x /usr/sbin/munged ] && [ -x /usr/sbin/mungekey ]; } || need_apt+=(munge)
if [ ${#need_apt[@]} -gt 0 ]; then
  echo "test.sh: installing ${need_apt[*]}" >&2
  apt-get update -qq && apt-get install -y -qq --no-install-recommends "${need_apt[@]}" >/dev/null
fi
if ! python3 -c 'import OpenImageIO, numpy' 2>/dev/null; then
  echo "test.sh: installing OpenImageIO (pip)" >&2
  python3 -m pip install -q openimageio numpy
fi
bash scripts/build-ktx2check.sh
# Missing outside tools fail the tests instead of skipping them.
export IBLBAKE_REQUIRE_TOOLS=1
cargo test --locked
