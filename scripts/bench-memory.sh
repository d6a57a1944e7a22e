#!/usr/bin/env bash
# Peak RSS and wall of whole bakes against probe and face size (issue 10), measured as
# processes with /usr/bin/time (the bench times bakes in-process, where RSS cannot be
# told apart). Probes: testdata/blender_sunset.hdr nearest-upsampled to 2048..16384 wide
# as flat RGBE .hdr (exact: same texels, the same radiance), made once in $DIR.
# Needs python3 with numpy. Usage: scripts/bench-memory.sh [DIR] > table.md
set -euo pipefail
cd "$(dirname "$0")/.."
dir="${1:-/tmp/iblbake-bench-memory}"
mkdir -p "$dir"
bin=target/release/iblbake
[ -x "$bin" ] || cargo build --release --locked >&2
python3 - "$dir" <<'PY'
import numpy as np, sys, os
d = sys.argv[1]
b = open("testdata/blender_sunset.hdr", "rb").read()
i = b.index(b"\n\n") + 2
j = b.index(b"\n", i); dims = b[i:j].split(); h, w = int(dims[1]), int(dims[3]); pos = j + 1
a = np.zeros((h, w, 4), np.uint8)
for y in range(h):  # new-style RLE scanlines
    pos += 4
    for c in range(4):
        x = 0
        while x < w:
            n = b[pos]; pos += 1
            if n > 128:
                n -= 128; a[y, x:x + n, c] = b[pos]; pos += 1
            else:
                a[y, x:x + n, c] = np.frombuffer(b[pos:pos + n], np.uint8); pos += n
            x += n
for f in (2, 8, 16):
    p = os.path.join(d, f"sunset-x{f}.hdr")
    if os.path.exists(p):
        continue
    with open(p + ".tmp", "wb") as o:
        o.write(b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y %d +X %d\n" % (h * f, w * f))
        for y in range(h):
            row = np.repeat(a[y], f, axis=0).tobytes()
            for _ in range(f):
                o.write(row)
    os.replace(p + ".tmp", p)
PY
echo "| probe | face | wall (s) | user (s) | sys (s) | peak RSS (MB) |"
echo "|---|---|---|---|---|---|"
run() {
  local probe="$1" face="$2"
  /usr/bin/time -f "%e %U %S %M" -o "$dir/time.txt" "$bin" bake "$probe" -o "$dir/out" --size "$face" --backend cpu >/dev/null
  read -r e u s m < "$dir/time.txt"
  echo "| $(basename "$probe") | $face | $e | $u | $s | $((m / 1024)) |"
}
for f in 2 8 16; do run "$dir/sunset-x$f.hdr" 256; done
for face in 512 1024 2048; do run "$dir/sunset-x2.hdr" "$face"; done
