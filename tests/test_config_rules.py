"""The value rules: bounds open or closed by name, integers that are not bools, one wording."""

from __future__ import annotations

import math

import pytest

from auv_ray.config_rules import (
    FLAG,
    POSITIVE,
    POSITIVE_INT,
    OneOf,
    OrNone,
    OrSchedule,
    Range,
    Weights,
    is_int,
)


def test_is_int_refuses_bools_and_floats():
    assert is_int(3) and is_int(0) and is_int(-2)
    assert not is_int(True) and not is_int(False) and not is_int(3.0) and not is_int("3")


@pytest.mark.parametrize(
    ("rule", "inside", "outside", "allowed"),
    [
        (Range(low=0.0, high=1.0), [0.0, 1, 0.5], [-0.1, 1.01], "a number in [0, 1]"),
        (Range(low=0.0, high=1.0, low_open=True), [1.0, 1e-9], [0.0, 2.0], "a number in (0, 1]"),
        (Range(low=0.0, high=1.0, high_open=True), [0.0, 0.99], [1.0], "a number in [0, 1)"),
        (POSITIVE, [1e-12, 1e12, math.inf], [0.0, -1.0], "a number > 0"),
        (Range(high=0.0), [-5, 0], [0.1], "a number <= 0"),
        (POSITIVE_INT, [1, 7], [0, 1.5, True], "an integer >= 1"),
        (
            Range(low=4, high=4096, integer=True),
            [4, 4096],
            [3, 4097, 8.0],
            "an integer in [4, 4096]",
        ),
    ],
)
def test_a_range_holds_what_its_bounds_say(rule, inside, outside, allowed):
    assert rule.allowed() == allowed
    for value in inside:
        assert rule.problem(value) is None, value
    for value in [*outside, math.nan, "1", None, [1]]:
        assert rule.problem(value) == f"must be {allowed}", value


def test_choices_flags_optionals_schedules_and_weights():
    tanh = OneOf(("tanh", "identity"))
    assert tanh.problem("tanh") is None
    assert tanh.problem("log") == "must be one of tanh, identity"
    assert tanh.problem(["tanh"]) == "must be one of tanh, identity"  # unhashable
    assert FLAG.problem(True) is None and FLAG.problem(1) == "must be true or false"
    assert OrNone(POSITIVE_INT).problem(None) is None
    assert OrNone(POSITIVE_INT).problem(0) == "must be an integer >= 1 or null"
    lr = OrSchedule(POSITIVE)
    assert lr.problem(3e-4) is None and lr.problem([[0, 1e-3], [1000, 1e-4]]) is None
    refusal = "must be a number > 0, or a list of [step, value] pairs of such values"
    assert lr.problem(-1.0) == lr.problem([[0, -1.0]]) == lr.problem([]) == refusal
    assert Weights().problem({"reward": 2.0}) is None and Weights().problem(None) is None
    assert Weights().problem({"reward": "high"}) == "must be a mapping of term name to number"
