"""grid_delta: float32 grid values as int32 step differences, given back bit for bit; off-grid input refused."""

from __future__ import annotations

import numpy as np
import pytest

from armstone.io.grid_delta import from_grid_delta, grid_delta

STEP = 2.0 ** -20


def _bits(a: np.ndarray) -> np.ndarray:
    return np.asarray(a, dtype=np.float32).view(np.uint32)


@pytest.mark.parametrize("shape", [(1,), (257,), (300, 3), (40, 2, 2), (0, 4)])
def test_seeded_grid_values_come_back_bit_for_bit(shape):
    rng = np.random.default_rng(len(shape) * 100 + shape[0])
    k = np.cumsum(rng.integers(-5000, 5000, size=shape), axis=0) + rng.integers(-2**24, 2**24, size=shape[1:])
    a = (k * STEP).astype(np.float32)
    a[rng.random(shape) < 0.1] = -0.0
    a[rng.random(shape) < 0.1] = 0.0
    coded = grid_delta(a, STEP)
    assert coded is not None
    delta, neg = coded
    assert delta.dtype == np.int32 and delta.shape == a.shape and (delta.ndim == 1 or delta.flags.f_contiguous)
    if len(a):
        np.testing.assert_array_equal(delta[0], np.rint(a[0].astype(np.float64) / STEP))  # the first row: its steps
    back = from_grid_delta(delta, neg, STEP)
    assert back.dtype == np.float32 and back.flags.c_contiguous
    np.testing.assert_array_equal(_bits(back), _bits(a))
    assert len(neg) == int(np.sum(np.signbit(a) & (a == 0)))


def test_what_it_cannot_give_back_is_refused():
    a = (np.arange(10) * STEP).astype(np.float32)
    assert grid_delta(a + np.float32(STEP / 4), STEP) is None  # off the grid
    for bad in (np.nan, np.inf, -np.inf):
        b = a.copy()
        b[3] = bad
        assert grid_delta(b, STEP) is None
    assert grid_delta(np.array([2.0 ** 31 * STEP], dtype=np.float32), STEP) is None  # a step beyond int32
    big = np.array([-1.5, 1.5], dtype=np.float32) * np.float32(2.0 ** 30 * STEP)
    assert grid_delta(big, STEP) is None  # each step within int32, their difference not
    assert grid_delta(a.astype(np.float64), STEP) is None  # float32 only
    assert grid_delta(np.float32(1.0), STEP) is None  # no time axis


def test_the_largest_differences_int32_holds_are_kept():
    coded = grid_delta(np.array([-(2**30), 2**30 - 64], dtype=np.float32), 1.0)  # difference 2^31 - 64
    assert coded is not None
    np.testing.assert_array_equal(from_grid_delta(*coded, 1.0), [-(2**30), 2**30 - 64])
