"""How a number is written in every report table: ``mean [low, high]``, a dash when undefined.

One formatter for the comparison, the sweep summary and the other tools' tables, so that a
rate, a return or an interval reads the same everywhere::

    shown(0.7, 0.4, 0.89, percent=True, digits=0)   # '70 % [40, 89]'
    shown(-80.0)                                    # '-80.0'
    shown(float("nan"))                             # '–'
    shown(0.001234, significant=3)                  # '0.00123'
"""

from __future__ import annotations

import math

from auv_ray.evaluation.stats import Estimate

MISSING = "–"


def shown(
    value: float | None,
    low: float = math.nan,
    high: float = math.nan,
    *,
    percent: bool = False,
    digits: int = 1,
    significant: int | None = None,
    n: int | None = None,
    of: int | None = None,
) -> str:
    """``value`` (× 100 with " %" when ``percent``) to ``digits`` decimals (or ``significant``
    digits), ``[low, high]`` when the bounds are finite, ``(n=k)`` when only ``n`` of ``of``
    values were there; ``–`` when the value is not finite or None."""
    if value is None or not math.isfinite(value):
        return MISSING
    scale, unit = (100.0, " %") if percent else (1.0, "")
    spec = f".{significant}g" if significant is not None else f".{digits}f"
    text = f"{scale * value:{spec}}{unit}"
    if math.isfinite(low) and math.isfinite(high):
        text += f" [{scale * low:{spec}}, {scale * high:{spec}}]"
    if n is not None and of is not None and n < of:
        text += f" (n={n})"
    return text


def shown_estimate(
    estimate: Estimate, *, percent: bool = False, digits: int = 1, of: int | None = None
) -> str:
    """:func:`shown` of an :class:`~auv_ray.evaluation.stats.Estimate` with its interval."""
    return shown(
        estimate.value,
        estimate.ci_low,
        estimate.ci_high,
        percent=percent,
        digits=digits,
        n=estimate.n,
        of=of,
    )
