"""The generated puff texture and the PNG writer."""

from __future__ import annotations

import struct
import zlib
from pathlib import Path

import numpy as np

from dynfx.clouds.texture import png_bytes, puff_texture

ASSET = Path(__file__).resolve().parents[2] / "src" / "dynfx" / "viewer" / "assets" / "puff.png"


def _decode_png(data: bytes) -> np.ndarray:
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, w = 8, b"", 0
    while pos < len(data):
        (n,) = struct.unpack(">I", data[pos : pos + 4])
        tag, body = data[pos + 4 : pos + 8], data[pos + 8 : pos + 8 + n]
        crc = struct.unpack(">I", data[pos + 8 + n : pos + 12 + n])[0]
        assert zlib.crc32(tag + body) & 0xFFFFFFFF == crc
        if tag == b"IHDR":
            w, h, depth, ctype = struct.unpack(">IIBB", body[:10])
            assert (depth, ctype) == (8, 6)
        elif tag == b"IDAT":
            idat += body
        pos += 12 + n
    raw = zlib.decompress(idat)
    rows = [raw[i * (1 + 4 * w) + 1 : (i + 1) * (1 + 4 * w)] for i in range(h)]
    return np.frombuffer(b"".join(rows), np.uint8).reshape(h, w, 4)


def test_puff_is_a_soft_round_blob():
    img = puff_texture(64)
    a = img[:, :, 3].astype(float)
    assert a[32, 32] > 100  # dense middle
    for y, x in [(0, 0), (0, 63), (63, 0), (63, 63), (0, 32), (32, 0)]:
        assert a[y, x] == 0  # clamped edges never show a seam
    # alpha falls off with radius on average
    yy, xx = np.mgrid[0:64, 0:64]
    r = np.hypot(xx - 31.5, yy - 31.5)
    assert a[r < 8].mean() > a[(r > 16) & (r < 24)].mean() > a[(r > 26) & (r < 31)].mean()
    # noisy, not a perfect gradient
    ring = a[(r > 12) & (r < 14)]
    assert ring.std() > 3


def test_texture_is_deterministic_and_png_round_trips():
    img = puff_texture(32)
    assert np.array_equal(img, puff_texture(32))
    assert np.array_equal(_decode_png(png_bytes(img)), img)


def test_committed_asset_is_the_generated_texture():
    assert np.array_equal(_decode_png(ASSET.read_bytes()), puff_texture())
