#!/usr/bin/env python3
# SPDX-License-Identifier: Zlib
"""Recompresses a PNG of `pepfap render --3d` (stored zlib blocks: as large as the raw pixels)
with zlib level 9 and the Paeth-free 'up' filter, for the pictures committed under docs/.
The pixels stay the same (tests/face3d/png_check.py --same compares them).

    png_pack.py IN.png OUT.png
"""
import struct
import sys
import zlib


def chunk(kind, body):
    return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF)


data = open(sys.argv[1], "rb").read()
pos, ihdr, idat = 8, None, b""
while pos < len(data):
    n, kind = struct.unpack(">I4s", data[pos:pos + 8])
    if kind == b"IHDR":
        ihdr = data[pos + 8:pos + 8 + n]
    elif kind == b"IDAT":
        idat += data[pos + 8:pos + 8 + n]
    pos += 12 + n
w, h = struct.unpack(">II", ihdr[:8])
raw = zlib.decompress(idat)
stride = 1 + 3 * w
out = bytearray()
prev = bytes(3 * w)
for y in range(h):
    row = raw[y * stride + 1:(y + 1) * stride]
    out.append(2)  # filter 'up'
    out += bytes((a - b) & 0xFF for a, b in zip(row, prev))
    prev = row
png = data[:8] + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(bytes(out), 9)) + chunk(b"IEND", b"")
open(sys.argv[2], "wb").write(png)
