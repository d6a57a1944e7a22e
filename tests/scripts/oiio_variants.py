"""Writes EXR variants of one probe with OpenImageIO (the OpenEXR library), one per
compression x pixel type x layout, into OUTDIR, and prints their names as JSON.

Usage: python3 oiio_variants.py PROBE OUTDIR
"""
import json
import os
import sys

import OpenImageIO as oiio

src, outdir = sys.argv[1], sys.argv[2]
buf = oiio.ImageBuf(src)
names = []
for compression in ["none", "rle", "zips", "zip", "piz", "pxr24", "b44", "b44a", "dwaa", "dwab"]:
    for pixel in ["half", "float"]:
        for tiled in [False, True]:
            for alpha in [False, True]:
                if (tiled or alpha) and compression not in ("zip", "piz", "dwab"):
                    continue
                b = buf.copy()
                if alpha:
                    b = oiio.ImageBufAlgo.channels(b, (0, 1, 2, 1.0), ("R", "G", "B", "A"))
                spec = b.spec()
                spec.attribute("compression", compression)
                name = f"{compression}_{pixel}_{'tiled' if tiled else 'scan'}_{'rgba' if alpha else 'rgb'}.exr"
                path = os.path.join(outdir, name)
                b.set_write_format(oiio.HALF if pixel == "half" else oiio.FLOAT)
                if tiled:
                    b.set_write_tiles(32, 32)
                b.specmod().attribute("compression", compression)
                if not b.write(path):
                    sys.exit(f"write {name}: {b.geterror()}")
                names.append(name)
print(json.dumps(names))
