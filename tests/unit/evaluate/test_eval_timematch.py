import numpy as np
import pytest

from armstone.evaluate.timematch import monotone_support, resample_at, stats_mm, translation_errors


@pytest.mark.parametrize("seed", range(5))
def test_monotone_support_is_strictly_increasing_and_keeps_first_of_each_new_maximum(seed):
    rng = np.random.default_rng(seed)
    s = np.cumsum(rng.choice([0.0, 0.0, 0.001, 0.002, -0.0005], size=500))
    idx = monotone_support(s)
    assert idx[0] == 0
    assert np.all(np.diff(s[idx]) > 0)
    # every sample not kept is at or below the running maximum before it
    dropped = np.setdiff1d(np.arange(len(s)), idx)
    running = np.maximum.accumulate(s)
    assert np.all(s[dropped] <= running[dropped - 1])


def test_resample_at_is_exact_on_linear_data_and_rejects_unsorted_abscissae():
    x = np.linspace(0.0, 2.0, 11)
    v = np.column_stack([3 * x + 1, -x, np.full_like(x, 5.0)])
    q = np.array([0.05, 0.7, 1.99])
    np.testing.assert_allclose(resample_at(q, x, v), np.column_stack([3 * q + 1, -q, np.full_like(q, 5.0)]))
    with pytest.raises(ValueError, match="strictly increasing"):
        resample_at(q, x[::-1], v)


@pytest.mark.parametrize("seed", range(4))
def test_a_lag_on_a_straight_line_is_all_along_track(seed):
    rng = np.random.default_rng(seed)
    heading = rng.uniform(-np.pi, np.pi)
    v, lag, dt = 0.03, rng.uniform(0.1, 0.5), 0.01
    t = np.arange(0.0, 20.0, dt)
    direction = np.array([np.cos(heading), np.sin(heading), 0.0])
    ref = t[:, None] * v * direction
    true = (t[:, None] - lag) * v * direction + [0.0, 0.0, -0.002]
    e = translation_errors(ref, true)
    np.testing.assert_allclose(e.along, -v * lag, atol=1e-12)
    np.testing.assert_allclose(e.cross, 0.0, atol=1e-12)
    np.testing.assert_allclose(e.vertical, -0.002, atol=1e-12)
    np.testing.assert_allclose(e.norm, np.hypot(v * lag, 0.002), atol=1e-12)


def test_a_lateral_offset_is_all_cross_track_and_a_still_reference_gives_no_split():
    t = np.linspace(0.0, 1.0, 101)
    ref = np.column_stack([t, np.zeros_like(t), np.zeros_like(t)])
    e = translation_errors(ref, ref + [0.0, 0.004, 0.0])
    np.testing.assert_allclose(e.cross, 0.004)
    np.testing.assert_allclose(e.along, 0.0, atol=1e-15)
    still = translation_errors(np.zeros((10, 3)), np.full((10, 3), 0.001))
    assert np.all(np.isnan(still.along)) and np.all(np.isnan(still.cross))
    np.testing.assert_allclose(still.norm, np.sqrt(3) * 0.001)


def test_stats_mm_of_a_known_series():
    s = stats_mm(np.array([0.001, 0.003, np.nan, 0.002]), "ee")
    assert s["ee_mean_mm"] == pytest.approx(2.0)
    assert s["ee_max_mm"] == pytest.approx(3.0)
    assert s["ee_std_mm"] == pytest.approx(np.std([1.0, 3.0, 2.0]))
    assert np.isnan(stats_mm(np.array([]), "x")["x_mean_mm"])


def test_best_time_shift_finds_a_synchronisation_offset_and_leaves_tracking_error():
    from armstone.evaluate.timematch import best_time_shift

    rng = np.random.default_rng(3)
    t = np.arange(0.0, 30.0, 0.01)

    def path(tt):  # a 3 cm/s wiggle, like a print
        return np.column_stack([0.03 * tt, 0.05 * np.sin(0.4 * tt), np.full_like(tt, 0.1)])

    ref = path(t)
    lag = 0.23
    true = path(t - lag) + rng.normal(0.0, 2e-4, size=ref.shape)
    on = (t > 2.0) & (t < 28.0)
    got = best_time_shift(t, ref, true, on, max_shift_s=0.5, step_s=0.01)
    assert got.shift_s == pytest.approx(lag, abs=0.005)
    matched = np.linalg.norm(true[on] - ref[on], axis=1).mean()
    assert matched > 5e-3  # the lag costs ~7 mm at 3 cm/s
    assert got.norm.mean() < 4e-4  # what is left is the noise
    # an offset outside the search range is not found, and no shift is needed for no lag
    assert best_time_shift(t, ref, ref, on, 0.1, 0.01).shift_s == pytest.approx(0.0, abs=1e-3)
    assert best_time_shift(t, ref, true, on, 0.1, 0.01).shift_s == pytest.approx(0.1, abs=1e-3)
    assert np.isnan(best_time_shift(t, ref, true, np.zeros_like(on), 0.5, 0.01).shift_s)
    with pytest.raises(ValueError):
        best_time_shift(t, ref, true, on, 0.5, 0.0)
