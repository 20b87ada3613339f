"""PNG files of the figures, written from the canvas matplotlib draws.

matplotlib saves a PNG through Pillow, which tries four row filters on every row (what that
costs a figure: docs/speed.md). `save_png` asks matplotlib for the same canvas
unencoded (`savefig(format="rgba")`) and writes it here (`png_bytes`): 8-bit RGBA rows
without a filter, deflated at zlib level 5 in 256-row slices (memory bounded at any dpi);
the same pixels, text chunks and dpi as Pillow's file, about its size (tests/
test_plots_envelope.py). A speed trick: what it saves is in docs/speed.md ("The speed
tricks that stay"; bench/bench_tricks.py, `matplotlib-png`). Its fallback is matplotlib's
own writer (`save_png(..., own=False)`), also used whenever the drawn canvas is not the
size the renderer reports.
"""
from __future__ import annotations

import io
import struct
import zlib
from pathlib import Path

import matplotlib
import numpy as np

PNG_ZLIB_LEVEL = 5
_ROWS_PER_SLICE = 256


def _chunk(kind: bytes, data: bytes) -> bytes:
    return (struct.pack(">I", len(data)) + kind + data
            + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF))


def png_bytes(rgba: np.ndarray, text: dict[str, str], dpi: float) -> bytes:
    """A PNG file of the image rgba ((height, width, 4) uint8, top row first): the chunks
    Pillow writes for matplotlib (IHDR, one tEXt per `text` entry, or iTXt when the value
    is not Latin-1, pHYs from dpi, IDAT, IEND); the rows unfiltered, deflated at
    PNG_ZLIB_LEVEL."""
    h, w, _ = rgba.shape
    out = [b"\x89PNG\r\n\x1a\n",
           _chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 6, 0, 0, 0))]
    for key, value in text.items():
        k = key.encode("latin-1")
        try:
            out.append(_chunk(b"tEXt", k + b"\0" + value.encode("latin-1")))
        except UnicodeEncodeError:
            out.append(_chunk(b"iTXt", k + b"\0\0\0\0\0" + value.encode("utf-8")))
    ppm = int(dpi / 0.0254 + 0.5)
    out.append(_chunk(b"pHYs", struct.pack(">IIB", ppm, ppm, 1)))
    z = zlib.compressobj(PNG_ZLIB_LEVEL, zlib.DEFLATED, 15, 9)
    rows = np.empty((min(h, _ROWS_PER_SLICE), 1 + 4 * w), dtype=np.uint8)
    rows[:, 0] = 0                                   # filter type 0 (none) on every row
    data = []
    for r0 in range(0, h, _ROWS_PER_SLICE):
        part = rgba[r0:r0 + _ROWS_PER_SLICE]
        rows[:len(part), 1:] = part.reshape(len(part), 4 * w)
        data.append(z.compress(rows[:len(part)].tobytes()))
    data.append(z.flush())
    out.append(_chunk(b"IDAT", b"".join(data)))
    out.append(_chunk(b"IEND", b""))
    return b"".join(out)


def _canvas(fig, dpi: float) -> np.ndarray | None:
    """The RGBA canvas savefig draws for a PNG at dpi ((height, width, 4) uint8), None when
    its size is not the renderer's."""
    buf = io.BytesIO()
    fig.savefig(buf, dpi=dpi, format="rgba")          # the canvas of a PNG save, unencoded
    renderer = fig.canvas.renderer                    # the one that drew it (at dpi)
    w, h = int(renderer.width), int(renderer.height)
    if buf.tell() != 4 * w * h:
        return None
    return np.frombuffer(buf.getbuffer(), dtype=np.uint8).reshape(h, w, 4)


def save_png(fig, path, dpi: float, metadata: dict | None = None, *, own: bool = True) -> Path:
    """fig.savefig(path, dpi=dpi, format="png", metadata=metadata): written by png_bytes
    from the canvas savefig draws (metadata as matplotlib's PNG writer takes it: its
    Software entry first, entries with a None value left out), or by matplotlib itself
    (own=False, or a canvas of another size than its renderer's)."""
    rgba = _canvas(fig, dpi) if own else None
    if rgba is None:
        fig.savefig(path, dpi=dpi, format="png", metadata=metadata)
        return Path(path)
    text = {"Software": f"Matplotlib version{matplotlib.__version__}, https://matplotlib.org/",
            **(metadata or {})}
    Path(path).write_bytes(png_bytes(rgba, {k: v for k, v in text.items() if v is not None}, dpi))
    return Path(path)
