#!/usr/bin/env bash
# The first README command: builds iblbake (release) and runs it on a probe shipped in
# testdata/, writing into out/.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --locked
mkdir -p out
./target/release/iblbake info testdata/pmndrs_apartment.exr
./target/release/iblbake bake testdata/pmndrs_apartment.exr -o out --json
ls -l out/
