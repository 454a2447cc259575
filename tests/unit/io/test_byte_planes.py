"""Byte planes (armstone.io.byte_planes): lossless, and what they are for (smooth columns deflate)."""

from __future__ import annotations

import zlib

import numpy as np
import pytest

from armstone.io.byte_planes import from_byte_planes, to_byte_planes


@pytest.mark.parametrize("a", [
    np.random.default_rng(0).normal(size=(7, 3)),
    np.random.default_rng(1).normal(size=11),
    np.array([-0.0, np.nan, np.inf, -np.inf, 5e-324]),
    np.zeros((0, 3)),
    np.arange(40, dtype=np.int32).reshape(5, 2, 4),
])
def test_the_planes_give_the_array_back_bit_for_bit(a):
    back = from_byte_planes(to_byte_planes(a), a.dtype, a.shape[1:])
    assert back.shape == a.shape and back.dtype == a.dtype and back.tobytes() == a.tobytes()


def test_the_planes_hold_whole_rows_or_say_so():
    with pytest.raises(ValueError, match="whole rows"):
        from_byte_planes(np.zeros(23, dtype=np.uint8), np.float64, (3,))


def test_a_smooth_path_deflates_smaller_as_planes():
    # a 2 m circle at 100 Hz with 20 um of noise (a real bowtie layer's bead: 1.92 MB against 3.31 MB)
    rng = np.random.default_rng(2)
    t = np.arange(20000) * 0.01
    path = np.column_stack([np.cos(0.02 * t), np.sin(0.02 * t), np.full_like(t, 0.016)])
    path += rng.normal(scale=2e-5, size=path.shape)
    plain = len(zlib.compress(np.asfortranarray(path).tobytes(order="F"), 1))
    planes = len(zlib.compress(to_byte_planes(path).tobytes(), 1))
    assert planes < plain
