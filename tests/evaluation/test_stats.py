"""Confidence intervals: Wilson for rates, Student's t for means."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from auv_ray.evaluation.stats import mean_estimate, rate_estimate, wilson_interval


def test_wilson_matches_the_textbook_value():
    # 384 successes in 500 episodes (the thesis result): p = 0.768, Wilson 95 % [0.729, 0.803]
    e = wilson_interval(384, 500)
    assert e.value == pytest.approx(0.768)
    assert e.ci_low == pytest.approx(0.7290, abs=5e-4)
    assert e.ci_high == pytest.approx(0.8026, abs=5e-4)
    assert e.method == "wilson" and e.n == 500


def test_wilson_stays_inside_unit_interval_at_the_extremes():
    zero, full = wilson_interval(0, 10), wilson_interval(10, 10)
    assert zero.ci_low == 0.0 and 0.2 < zero.ci_high < 0.35
    assert full.ci_high == 1.0 and 0.65 < full.ci_low < 0.8


@given(st.integers(1, 400), st.data())
def test_wilson_contains_the_estimate_and_narrows_with_n(n, data):
    k = data.draw(st.integers(0, n))
    e = wilson_interval(k, n)
    assert 0.0 <= e.ci_low <= e.value <= e.ci_high <= 1.0
    bigger = wilson_interval(4 * k, 4 * n)
    assert bigger.ci_high - bigger.ci_low <= e.ci_high - e.ci_low + 1e-12


def test_wilson_coverage_is_near_95_percent():
    rng = np.random.default_rng(0)
    p, n, trials = 0.3, 60, 4000
    hits = 0
    for k in rng.binomial(n, p, size=trials):
        e = wilson_interval(int(k), n)
        hits += e.ci_low <= p <= e.ci_high
    assert 0.93 <= hits / trials <= 0.97


def test_student_t_interval_matches_the_formula():
    values = [1.0, 2.0, 3.0, 4.0, 10.0]
    e = mean_estimate(values)
    sd = np.std(values, ddof=1)
    half = 2.7764451051977987 * sd / math.sqrt(5)  # t(0.975, 4)
    assert e.value == pytest.approx(4.0)
    assert (e.ci_low, e.ci_high) == pytest.approx((4.0 - half, 4.0 + half))
    assert e.method == "student-t"


def test_student_t_coverage_is_near_95_percent():
    rng = np.random.default_rng(1)
    hits = 0
    for _ in range(3000):
        e = mean_estimate(rng.normal(5.0, 2.0, size=8))
        hits += e.ci_low <= 5.0 <= e.ci_high
    assert 0.93 <= hits / 3000 <= 0.97


def test_mean_skips_nan_and_handles_tiny_samples():
    assert mean_estimate([1.0, math.nan, 3.0]).value == 2.0
    single = mean_estimate([7.0])
    assert single.value == 7.0 and math.isnan(single.ci_low)
    assert math.isnan(mean_estimate([]).value)


def test_rate_estimate_counts_flags():
    e = rate_estimate([True, False, True, True])
    assert e.value == 0.75 and e.n == 4


def test_invalid_counts_are_rejected():
    with pytest.raises(ValueError, match="successes"):
        wilson_interval(5, 3)
