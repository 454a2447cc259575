"""Byte planes: an array stored as the planes of its bytes, each column's first bytes, then its
second bytes, and so on, before a fast deflate.

The high bytes of a smooth float64 series change slowly and sit together, so deflate at level 1
finds them: a bowtie layer's bead (173,103 nozzle positions, times and arc lengths) is 1.92 MB in
0.06 s of CPU against 2.12 MB in 3.9 s as LZMA of the plain columns, and 3.31 MB deflated plain
(measured at stop 26 on the cold main job's layer 0). Lossless: :func:`from_byte_planes` gives the
same array back, bit for bit (NaN payloads and ``-0.0`` included). Little-endian on every machine.
"""

from __future__ import annotations

import numpy as np


def to_byte_planes(a: np.ndarray) -> np.ndarray:
    """``a`` (n, *tail) as a 1-D uint8 array: byte plane by byte plane, in each the columns of
    ``tail`` one after the other, in each its n rows."""
    a = np.ascontiguousarray(a)
    a = a.astype(a.dtype.newbyteorder("<"), copy=False)
    d = a.ndim
    b = a.view(np.uint8).reshape(*a.shape, a.itemsize)
    return np.ascontiguousarray(b.transpose(d, *range(d - 1, -1, -1))).reshape(-1)


def from_byte_planes(planes: np.ndarray, dtype: str | np.dtype, tail: tuple[int, ...] = ()) -> np.ndarray:
    """The array :func:`to_byte_planes` made, of ``dtype`` and shape ``(n, *tail)``.

    Raises
    ------
    ValueError
        If the planes do not hold a whole number of rows of that shape.
    """
    dt = np.dtype(dtype).newbyteorder("<")
    per_row = dt.itemsize * int(np.prod(tail, dtype=np.int64))
    p = np.asarray(planes, dtype=np.uint8).reshape(-1)
    if per_row == 0 or p.size % per_row:
        raise ValueError(f"{p.size} bytes are not whole rows of {dt} x {tail}")
    shape = (p.size // per_row, *tail)
    d = len(shape)
    b = p.reshape(dt.itemsize, *reversed(shape)).transpose(*range(d, 0, -1), 0)
    return np.ascontiguousarray(b).view(dt).reshape(shape).astype(np.dtype(dtype), copy=False)
