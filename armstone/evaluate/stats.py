"""Findings judged by statistics: a mean over seeds with its t interval, decided against a band.

A claim compares a per-seed number (a paired difference, a ratio, a maximum) with a limit. One
seed's number says nothing about the spread, so the verdict looks at the 95 % interval of the mean
over seeds: the claim *holds* when the whole interval is on its side of the limit, *does not
hold* when the whole interval is on the other side, and is *inconclusive* otherwise (including
when fewer than two seeds were run: no spread, no interval).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Literal

import numpy as np

Verdict = Literal["holds", "does not hold", "inconclusive"]


@dataclass(frozen=True)
class MeanInterval:
    """The mean of per-seed values and its two-sided Student-t confidence interval.

    Attributes
    ----------
    n : int
        Number of finite values (seeds).
    mean : float
        NaN when ``n == 0``.
    lo, hi : float
        Interval bounds; ``-inf, inf`` when ``n < 2`` (no spread to judge by).
    confidence : float
    """

    n: int
    mean: float
    lo: float
    hi: float
    confidence: float

    def text(self, unit: str = "", scale: float = 1.0, digits: int = 2) -> str:
        """``"0.12 mm [-0.03, 0.27] (95 %, n = 3)"``; the values multiplied by ``scale``."""
        u = f" {unit}" if unit else ""
        if self.n == 0:
            return "no value"
        m = f"{scale * self.mean:.{digits}f}{u}"
        if self.n < 2:
            return f"{m} (one seed: no interval)"
        return (f"{m} [{scale * self.lo:.{digits}f}, {scale * self.hi:.{digits}f}] "
                f"({100 * self.confidence:g} %, n = {self.n})")


def mean_interval(values: Iterable[float], confidence: float = 0.95) -> MeanInterval:
    """Mean of ``values`` with the t interval ``mean +- t_{(1+c)/2, n-1} * sd / sqrt(n)``.

    Parameters
    ----------
    values : iterable of float
        One value per seed; NaNs are left out.
    confidence : float
        In (0, 1).
    """
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must lie in (0, 1), got {confidence}")
    v = np.asarray(list(values), dtype=np.float64)
    v = v[np.isfinite(v)]
    n = int(v.size)
    if n == 0:
        return MeanInterval(0, float("nan"), -math.inf, math.inf, confidence)
    mean = float(v.mean())
    if n < 2:
        return MeanInterval(1, mean, -math.inf, math.inf, confidence)
    from scipy.stats import t as student_t

    half = float(student_t.ppf(0.5 + 0.5 * confidence, n - 1)) * float(v.std(ddof=1)) / math.sqrt(n)
    return MeanInterval(n, mean, mean - half, mean + half, confidence)


def at_most(iv: MeanInterval, limit: float) -> Verdict:
    """Claim ``mean <= limit``: holds if ``hi <= limit``, fails if ``lo > limit``."""
    if iv.n >= 2 and iv.hi <= limit:
        return "holds"
    if iv.n >= 2 and iv.lo > limit:
        return "does not hold"
    return "inconclusive"


def at_least(iv: MeanInterval, limit: float) -> Verdict:
    """Claim ``mean >= limit``: holds if ``lo >= limit``, fails if ``hi < limit``."""
    if iv.n >= 2 and iv.lo >= limit:
        return "holds"
    if iv.n >= 2 and iv.hi < limit:
        return "does not hold"
    return "inconclusive"


def within(iv: MeanInterval, low: float, high: float) -> Verdict:
    """Claim ``low <= mean <= high``: holds if the interval lies inside, fails if it lies outside."""
    if low > high:
        raise ValueError(f"low {low} > high {high}")
    if iv.n >= 2 and low <= iv.lo and iv.hi <= high:
        return "holds"
    if iv.n >= 2 and (iv.hi < low or iv.lo > high):
        return "does not hold"
    return "inconclusive"
