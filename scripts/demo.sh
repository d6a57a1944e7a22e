#!/usr/bin/env bash
# The first README command: builds iblbake (release) and runs it on a probe shipped in
# testdata/, writing into out/.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --locked
mkdir -p out
./target/release/iblbake info testdata/pmndrs_apartment.exr
./target/release/iblbake lut --variant smith --size 128 -o out/brdf_smith.ktx2
./target/release/iblbake lut --variant schlick --size 128 -o out/brdf_schlick.png
ls -l out/
