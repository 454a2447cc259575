import math

import numpy as np
import pytest

from armstone.evaluate.stats import at_least, at_most, mean_interval, within


def test_interval_is_the_student_t_one():
    iv = mean_interval([1.0, 2.0, 3.0])
    # sd = 1, t_{0.975, 2} = 4.302653
    assert iv.n == 3 and iv.mean == pytest.approx(2.0)
    assert iv.hi - iv.mean == pytest.approx(4.302653 / math.sqrt(3), rel=1e-6)
    assert iv.mean - iv.lo == pytest.approx(iv.hi - iv.mean)


def test_nans_are_left_out_and_one_seed_has_no_interval():
    iv = mean_interval([float("nan"), 0.3])
    assert iv.n == 1 and iv.mean == 0.3 and iv.lo == -math.inf and iv.hi == math.inf
    assert at_most(iv, 1.0) == at_least(iv, 0.0) == within(iv, 0.0, 1.0) == "inconclusive"
    assert "one seed" in iv.text("mm")
    assert mean_interval([]).n == 0


def test_verdicts_follow_the_interval_against_the_limit():
    tight_low = mean_interval([0.0, 0.01, -0.01])
    assert at_most(tight_low, 0.1) == "holds"
    assert at_least(tight_low, 0.1) == "does not hold"
    wide = mean_interval([-1.0, 1.0, 0.05])
    assert at_most(wide, 0.1) == "inconclusive"
    assert at_least(wide, 0.1) == "inconclusive"
    high = mean_interval([1.0, 1.1, 0.9])
    assert at_most(high, 0.1) == "does not hold"
    assert within(high, 0.5, 2.0) == "holds"
    assert within(high, 2.0, 3.0) == "does not hold"
    assert within(mean_interval([1.0, 3.0]), 0.5, 2.0) == "inconclusive"
    with pytest.raises(ValueError):
        within(high, 2.0, 1.0)
    with pytest.raises(ValueError):
        mean_interval([1.0, 2.0], confidence=1.0)


def test_the_95_percent_interval_covers_the_true_mean_about_95_percent_of_the_time():
    rng = np.random.default_rng(0)
    trials, hits = 4000, 0
    for _ in range(trials):
        iv = mean_interval(rng.normal(3.0, 2.0, size=4))
        hits += iv.lo <= 3.0 <= iv.hi
    assert hits / trials == pytest.approx(0.95, abs=0.012)
