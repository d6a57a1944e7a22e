"""Reads an image with OpenImageIO and writes its first three channels as little-endian
f32 (row 0 first) to OUT, then prints OIIO's own per-channel statistics as JSON.

Usage: python3 oiio_dump.py IMAGE OUT.raw
"""
import json
import sys

import numpy as np
import OpenImageIO as oiio

src, out = sys.argv[1], sys.argv[2]
buf = oiio.ImageBuf(src)
if buf.has_error:
    sys.exit(f"oiio: {buf.geterror()}")
spec = buf.spec()
px = buf.get_pixels(oiio.FLOAT)  # (height, width, channels)
rgb = np.ascontiguousarray(px[:, :, :3], dtype="<f4")
rgb.tofile(out)
stats = oiio.ImageBufAlgo.computePixelStats(buf)
print(json.dumps({
    "width": spec.width,
    "height": spec.height,
    "nchannels": spec.nchannels,
    "min": list(stats.min)[:3],
    "max": list(stats.max)[:3],
    "avg": list(stats.avg)[:3],
    "nancount": list(stats.nancount)[:3],
    "infcount": list(stats.infcount)[:3],
}))
