"""A MATLAB Level-5 MAT-file written one variable at a time, each variable's data streamed from a file.

`scipy.io.savemat` holds every variable in memory; a 10-minute recording's channel is 123 MB of doubles, so
the exporter writes column vectors here instead, copying each from its spool file in pieces (constant
memory). The layout is the MathWorks "MAT-File Format" (Level 5): a 128-byte header, then one miMATRIX
element per variable (array flags, dimensions, name, real part), each sub-element padded to 8 bytes;
`scipy.io.loadmat` reads it back.
"""

from __future__ import annotations

import struct
from pathlib import Path
from typing import BinaryIO

import numpy as np

__all__ = ["MatWriter"]

MI_INT8, MI_UINT16, MI_INT32, MI_UINT32, MI_DOUBLE, MI_MATRIX = 1, 4, 5, 6, 9, 14
MX_CHAR_CLASS, MX_DOUBLE_CLASS = 4, 6
COPY_BYTES = 1 << 20


def _pad(n: int) -> int:
    return (8 - n % 8) % 8


class MatWriter:
    """Variables appended to a Level-5 MAT-file: `column` (a double column vector from a spool file of
    float64) and `strings` (a char matrix, one padded row per string)."""

    def __init__(self, f: BinaryIO, description: str = "rotor_rig export") -> None:
        self._f = f
        text = f"MATLAB 5.0 MAT-file, {description}".encode("ascii", "replace")[:116].ljust(116, b" ")
        f.write(text + b" " * 8 + struct.pack("<H", 0x0100) + b"IM")

    def _head(self, name: str, cls: int, rows: int, cols: int, data_type: int, data_bytes: int) -> None:
        raw = name.encode("ascii")
        if not raw or len(raw) > 63 or not (raw[:1].isalpha() and raw.replace(b"_", b"").isalnum()):
            raise ValueError(f"not a MATLAB variable name: {name!r}")
        size = 16 + 16 + 8 + len(raw) + _pad(len(raw)) + 8 + data_bytes + _pad(data_bytes)
        w = self._f.write
        w(struct.pack("<II", MI_MATRIX, size))
        w(struct.pack("<IIII", MI_UINT32, 8, cls, 0))
        w(struct.pack("<IIii", MI_INT32, 8, rows, cols))
        w(struct.pack("<II", MI_INT8, len(raw)) + raw + b"\0" * _pad(len(raw)))
        w(struct.pack("<II", data_type, data_bytes))

    def column(self, name: str, spool: Path) -> None:
        """The float64 values of ``spool`` (raw little-endian) as an n × 1 double variable ``name``."""
        n_bytes = spool.stat().st_size
        self._head(name, MX_DOUBLE_CLASS, n_bytes // 8, 1, MI_DOUBLE, n_bytes)
        with spool.open("rb") as src:
            while chunk := src.read(COPY_BYTES):
                self._f.write(chunk)
        self._f.write(b"\0" * _pad(n_bytes))

    def strings(self, name: str, values: list[str]) -> None:
        """``values`` as a char matrix (one row per string, padded with blanks, as MATLAB's char() does)."""
        width = max((len(v) for v in values), default=0)
        codes = np.full((len(values), width), ord(" "), dtype="<u2")
        for i, v in enumerate(values):
            codes[i, :len(v)] = [min(ord(c), 0xFFFF) for c in v]
        data = codes.tobytes(order="F")
        self._head(name, MX_CHAR_CLASS, len(values), width, MI_UINT16, len(data))
        self._f.write(data + b"\0" * _pad(len(data)))
