"""Float32 samples on a fixed grid stored as int32 differences of their grid steps along time.

A table of float32 values that are all whole multiples ``k * step`` of a power-of-two ``step``
(the simulate trace's poses and commands, :data:`armstone.sim.trace.GRID`) is stored as the
differences ``k[i] - k[i - 1]`` along its first axis (time), ``k[-1] = 0``, so the first row holds
``k[0]`` itself, as int32, and deflated column by column. Smooth samples differ by a few steps:
a bowtie layer's trace deflated at level 1 is 13.0 MB, compressed in 0.44 s of CPU (0.6-0.8 s with the
rounding and this coding, ``benchmarks/bench_trace_io.py``), against 16.8 MB for the float32 values
deflated alike in 3.5 s, and 11.0 MB for them as LZMA in 15-19 s. Decoding is a cumulative sum:
``k * step`` is exact in float64 and, being a float32 value the encoder verified, in float32.
The sign of zero is the one thing the steps lose (rounding a tiny negative value to the grid gives
``-0.0``): the flat indices (C order) of the ``-0.0`` values are kept beside, so decoding gives back
the float32 values bit for bit. :func:`grid_delta` refuses (returns None for) anything it could not
give back so: a value off the grid, NaN or inf, or steps or differences beyond int32.
"""

from __future__ import annotations

import numpy as np

_I32 = np.iinfo(np.int32)


def grid_delta(a: np.ndarray, step: float) -> tuple[np.ndarray, np.ndarray] | None:
    """``(delta, negative_zero)`` of float32 ``a`` on the grid ``step``, or None when it is not.

    Parameters
    ----------
    a : ndarray of float32, shape (n, ...)
        Samples along the first axis.
    step : float
        The grid, a power of two (so ``k * step`` is exact).

    Returns
    -------
    delta : ndarray of int32, shape (n, ...), Fortran order
        ``k[i] - k[i - 1]`` along axis 0 with ``k[-1] = 0``, ``k = a / step``.
    negative_zero : ndarray of int64, shape (m,)
        Flat indices (C order) where ``a`` is ``-0.0``.
    """
    a = np.asarray(a)
    if a.dtype != np.float32 or a.ndim < 1:
        return None
    x = a.astype(np.float64) / step  # exact: a power-of-two step
    if not np.isfinite(x).all():
        return None
    k = np.rint(x)
    if not np.array_equal(k, x) or (k.size and (k.min() < _I32.min or k.max() > _I32.max)):
        return None
    d = np.diff(k.astype(np.int64), axis=0, prepend=np.zeros((1,) + a.shape[1:], dtype=np.int64))
    if d.size and (d.min() < _I32.min or d.max() > _I32.max):
        return None
    flat = a.reshape(-1)
    negative_zero = np.flatnonzero((flat == 0) & np.signbit(flat)).astype(np.int64)
    return np.asfortranarray(d.astype(np.int32)), negative_zero


def from_grid_delta(delta: np.ndarray, negative_zero: np.ndarray, step: float) -> np.ndarray:
    """The float32 values :func:`grid_delta` was given, C-ordered. Shape of ``delta``."""
    k = np.cumsum(np.asarray(delta, dtype=np.int64), axis=0)
    out = np.ascontiguousarray((k * float(step)).astype(np.float32))
    out.reshape(-1)[np.asarray(negative_zero, dtype=np.int64)] = np.float32(-0.0)
    return out
