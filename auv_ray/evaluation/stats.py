"""95 % confidence intervals for evaluation metrics.

Rates (success, collision) use the Wilson score interval (``scipy.stats.binomtest``), which
stays inside [0, 1] and is sensible at 0 % and 100 %. Means (progress, cross-track error, length,
return) use Student's t interval ``mean ± t(0.975, n−1)·s/√n`` (``scipy.stats.t.interval``); with
fewer than two values the interval is undefined (NaN bounds).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from scipy import stats

CONFIDENCE = 0.95


@dataclass(frozen=True)
class Estimate:
    """A point estimate with its confidence interval and how it was computed."""

    value: float
    ci_low: float
    ci_high: float
    n: int
    method: str  # "wilson" or "student-t"


def wilson_interval(successes: int, n: int, confidence: float = CONFIDENCE) -> Estimate:
    """Proportion ``successes / n`` with its Wilson score interval."""
    if n < 0 or not 0 <= successes <= n:
        raise ValueError(f"need 0 <= successes <= n, got successes={successes}, n={n}")
    if n == 0:
        return Estimate(math.nan, math.nan, math.nan, 0, "wilson")
    interval = stats.binomtest(successes, n).proportion_ci(confidence, method="wilson")
    low = 0.0 if successes == 0 else max(0.0, interval.low)  # exact at the ends: no rounding
    high = 1.0 if successes == n else min(1.0, interval.high)
    return Estimate(successes / n, float(low), float(high), n, "wilson")


def rate_estimate(flags: Sequence[bool], confidence: float = CONFIDENCE) -> Estimate:
    """Fraction of true ``flags``, Wilson interval."""
    return wilson_interval(int(sum(bool(f) for f in flags)), len(flags), confidence)


def mean_estimate(values: Sequence[float], confidence: float = CONFIDENCE) -> Estimate:
    """Mean of finite ``values`` with Student's t interval (NaN values are left out)."""
    finite = [float(v) for v in values if math.isfinite(float(v))]
    n = len(finite)
    if n == 0:
        return Estimate(math.nan, math.nan, math.nan, 0, "student-t")
    mean = sum(finite) / n
    if n < 2:
        return Estimate(mean, math.nan, math.nan, n, "student-t")
    sd = math.sqrt(sum((v - mean) ** 2 for v in finite) / (n - 1))
    if sd == 0.0:  # scipy needs a positive scale; every value equal: a zero-width interval
        return Estimate(mean, mean, mean, n, "student-t")
    low, high = stats.t.interval(confidence, n - 1, loc=mean, scale=sd / math.sqrt(n))
    return Estimate(mean, float(low), float(high), n, "student-t")
