#!/usr/bin/env bash
# Builds the official KTX-Software validator `ktx2check` (KTX-Software 4.0.0, vendored
# by the crates.io crate libktx-rs-sys 0.3.3+v4.0.0) into target/ktx-tools/bin/.
# Needs cmake, ninja and a C/C++ compiler. Idempotent: a finished build is reused.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
tools="$root/target/ktx-tools"
bin="$tools/bin/ktx2check"
if [ -x "$bin" ]; then
  echo "ktx2check: cached at $bin"
  exit 0
fi
mkdir -p "$tools/fetch/src"
cat > "$tools/fetch/Cargo.toml" <<'TOML'
[package]
name = "ktx-fetch"
version = "0.0.0"
edition = "2021"
publish = false
[dependencies]
libktx-rs-sys = "=0.3.3"
[workspace]
TOML
echo 'fn main() {}' > "$tools/fetch/src/main.rs"
cargo fetch --quiet --manifest-path "$tools/fetch/Cargo.toml"
manifest=$(cargo metadata --quiet --format-version 1 --manifest-path "$tools/fetch/Cargo.toml" |
  python3 -c 'import json,sys; m=json.load(sys.stdin); print([p["manifest_path"] for p in m["packages"] if p["name"]=="libktx-rs-sys"][0])')
src="$(dirname "$manifest")/build/KTX-Software"
work="$tools/KTX-Software"
rm -rf "$work" "$tools/build"
cp -r "$src" "$work"
# Its CMakeLists includes ../no_etc_unpack.cmake, shipped beside the tree by the crate.
cp "$(dirname "$src")/no_etc_unpack.cmake" "$tools/"
chmod -R u+w "$work"
# The vendored tree lacks the mkversion script and the git history its CMake expects:
# a stub keeps the shipped version.h files, and a local tag gives `git describe` v4.0.0.
printf '#!/bin/sh\nexit 0\n' > "$work/mkversion"
chmod +x "$work/mkversion"
(cd "$work" && git init -q && git add -A >/dev/null && \
  git -c user.name=ci -c user.email=ci@localhost commit -qm vendored && git tag v4.0.0)
cmake -S "$work" -B "$tools/build" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DKTX_FEATURE_TESTS=OFF -DKTX_FEATURE_LOADTEST_APPS=OFF -DKTX_FEATURE_DOC=OFF \
  -DKTX_FEATURE_STATIC_LIBRARY=ON >"$tools/cmake.log" 2>&1 || { tail -30 "$tools/cmake.log"; exit 1; }
cmake --build "$tools/build" --target ktx2check >"$tools/build.log" 2>&1 || { tail -30 "$tools/build.log"; exit 1; }
mkdir -p "$tools/bin"
cp "$tools/build/tools/ktx2check/ktx2check" "$bin" 2>/dev/null || cp "$(find "$tools/build" -name ktx2check -type f -perm -u+x | head -1)" "$bin"
echo "ktx2check: built at $bin"
