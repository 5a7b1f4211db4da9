"""What a configuration value may be, said once: a range, a choice, a flag.

The env config, the reward parameters, DreamerV2's settings and the sweep files all describe
their allowed values with these rules, so a range is written one way and reported one way::

    Range(low=0.0, high=1.0, low_open=True)    # 0 < value <= 1
    Range(low=1, integer=True)                 # an integer >= 1 (a bool is not an integer)
    OneOf(("tanh", "identity"))
    FLAG                                       # True or False

``rule.problem(value)`` is ``None`` for an allowed value, else the phrase that says what is
allowed (``"must be a number in (0, 1]"``); callers prefix the setting's name. The module depends
on nothing (``auv_ray.envs`` and ``auv_ray.algorithms`` both import it).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Protocol


def is_int(value: Any) -> bool:
    """An integer, not a bool (``True`` is an ``int`` to Python, never a count to a config)."""
    return isinstance(value, int) and not isinstance(value, bool)


def is_number(value: Any) -> bool:
    """An int (not a bool) or a float."""
    return is_int(value) or isinstance(value, float)


def _number_text(x: float) -> str:
    return str(x) if is_int(x) else f"{x:g}"


class Rule(Protocol):
    def allowed(self) -> str:
        """What is allowed, as the end of "must be ...", e.g. ``"an integer >= 1"``."""

    def problem(self, value: Any) -> str | None:
        """``None`` when ``value`` is allowed, else ``"must be <allowed>"``."""


@dataclass(frozen=True)
class Range:
    """A number between ``low`` and ``high`` (each bound closed unless marked open); with
    ``integer`` an int (a bool never is one). An unbounded side is ``-inf`` / ``inf``."""

    low: float = -math.inf
    high: float = math.inf
    low_open: bool = False
    high_open: bool = False
    integer: bool = False

    def allowed(self) -> str:
        kind = "an integer" if self.integer else "a number"
        if math.isinf(self.low) and math.isinf(self.high):
            return kind
        if math.isinf(self.high):
            return f"{kind} {'>' if self.low_open else '>='} {_number_text(self.low)}"
        if math.isinf(self.low):
            return f"{kind} {'<' if self.high_open else '<='} {_number_text(self.high)}"
        left, right = "(" if self.low_open else "[", ")" if self.high_open else "]"
        return f"{kind} in {left}{_number_text(self.low)}, {_number_text(self.high)}{right}"

    def contains(self, value: Any) -> bool:
        if not (is_int(value) if self.integer else is_number(value)) or math.isnan(value):
            return False
        above = value > self.low if self.low_open else value >= self.low
        below = value < self.high if self.high_open else value <= self.high
        return above and below

    def problem(self, value: Any) -> str | None:
        return None if self.contains(value) else f"must be {self.allowed()}"


@dataclass(frozen=True)
class OneOf:
    """One of a fixed set of values (names, usually)."""

    choices: tuple[Any, ...]

    def allowed(self) -> str:
        return "one of " + ", ".join(str(c) for c in self.choices)

    def problem(self, value: Any) -> str | None:
        try:
            return None if value in self.choices else f"must be {self.allowed()}"
        except TypeError:  # an unhashable value is no choice either
            return f"must be {self.allowed()}"


@dataclass(frozen=True)
class Flag:
    """``True`` or ``False`` (not 0 / 1, not "yes")."""

    def allowed(self) -> str:
        return "true or false"

    def problem(self, value: Any) -> str | None:
        return None if isinstance(value, bool) else f"must be {self.allowed()}"


FLAG = Flag()


@dataclass(frozen=True)
class OrNone:
    """``None`` or a value that ``rule`` allows."""

    rule: Rule

    def allowed(self) -> str:
        return f"{self.rule.allowed()} or null"

    def problem(self, value: Any) -> str | None:
        return (
            None
            if value is None or self.rule.problem(value) is None
            else f"must be {self.allowed()}"
        )


@dataclass(frozen=True)
class Weights:
    """A mapping of names to numbers (e.g. per-term loss scales); ``None`` is an empty one."""

    def allowed(self) -> str:
        return "a mapping of term name to number"

    def problem(self, value: Any) -> str | None:
        ok = value is None or (
            isinstance(value, Mapping) and all(is_number(v) for v in value.values())
        )
        return None if ok else f"must be {self.allowed()}"


@dataclass(frozen=True)
class OrSchedule:
    """A value that ``rule`` allows, or a schedule of them: a list of ``[step, value]`` pairs
    (RLlib's form for learning rates and coefficients that change during training)."""

    rule: Rule

    def allowed(self) -> str:
        return f"{self.rule.allowed()}, or a list of [step, value] pairs of such values"

    def problem(self, value: Any) -> str | None:
        if isinstance(value, list | tuple) and value:
            ok = all(
                isinstance(pair, list | tuple)
                and len(pair) == 2
                and is_int(pair[0])
                and self.rule.problem(pair[1]) is None
                for pair in value
            )
        else:
            ok = self.rule.problem(value) is None
        return None if ok else f"must be {self.allowed()}"


#: Common ranges.
POSITIVE = Range(low=0.0, low_open=True)
NON_NEGATIVE = Range(low=0.0)
UNIT_INTERVAL = Range(low=0.0, high=1.0)
POSITIVE_INT = Range(low=1, integer=True)
NON_NEGATIVE_INT = Range(low=0, integer=True)
