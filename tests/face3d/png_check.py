#!/usr/bin/env python3
# SPDX-License-Identifier: Zlib
"""make test-face3d: PNGs of `pepfap render --3d`, decoded independently (zlib, CRC-32).

    png_check.py FILE WIDTH HEIGHT      -> prints "W H distinct-colours" and checks the size
    png_check.py --differ A B           -> exit 1 unless the two images differ
    png_check.py --same A B             -> exit 1 unless the two images have the same pixels
"""
import struct
import sys
import zlib


def decode(path):
    data = open(path, "rb").read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG signature"
    pos, idat = 8, b""
    w = h = None
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        crc, = struct.unpack(">I", data[pos + 8 + n:pos + 12 + n])
        assert zlib.crc32(kind + body) & 0xFFFFFFFF == crc, f"bad CRC in {kind}"
        if kind == b"IHDR":
            w, h, depth, ctype = struct.unpack(">IIBB", body[:10])
            assert depth == 8 and ctype == 2, "not 8-bit RGB"
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    raw = zlib.decompress(idat)
    assert len(raw) == h * (1 + 3 * w), "wrong amount of pixel data"
    rows = [raw[y * (1 + 3 * w) + 1:(y + 1) * (1 + 3 * w)] for y in range(h)]
    out, prev = [], bytes(3 * w)
    for y in range(h):
        f, row = raw[y * (1 + 3 * w)], rows[y]
        assert f in (0, 2), "unexpected filter"
        if f == 2:  # up (png_pack.py)
            row = bytes((a + b) & 0xFF for a, b in zip(row, prev))
        out.append(row)
        prev = row
    return w, h, b"".join(out)


if sys.argv[1] == "--differ":
    a, b = decode(sys.argv[2]), decode(sys.argv[3])
    sys.exit(0 if a[:2] == b[:2] and a[2] != b[2] else 1)
if sys.argv[1] == "--same":
    sys.exit(0 if decode(sys.argv[2]) == decode(sys.argv[3]) else 1)
w, h, px = decode(sys.argv[1])
colours = len({px[i:i + 3] for i in range(0, len(px), 3)})
print(w, h, colours)
sys.exit(0 if (w, h) == (int(sys.argv[2]), int(sys.argv[3])) and colours > 200 else 1)
