"""Check the return ordering of thesis eq. 3.16 on classified trajectories.

    R(backwards) < R(circle) ≈ R(still) < 0 < R(progress) < R(success)        (3.16)

The chain is read as ordered groups
``[backwards] < [circle ≈ still] < [0] < [progress] < [success]`` and every pair implied by it is
checked, so a violation is named directly (``still < 0``) and not only through a broken neighbour. A
strict relation ``A < B`` between two classes holds when every trajectory of A has a lower return
than every trajectory of B (``max R(A) < min R(B)``): a reward that ranks one circling run above one
progressing run is exploitable. ``circle ≈ still`` holds when the class means differ by at most
``approx_rel_tol`` of the larger magnitude. Pairs involving a class without trajectories are
reported as not checked.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from itertools import combinations

import numpy as np

ZERO = "0"
ORDERED_GROUPS: tuple[tuple[str, ...], ...] = (
    ("backwards",),
    ("circle", "still"),
    (ZERO,),
    ("progress",),
    ("success",),
)


@dataclass(frozen=True)
class PairCheck:
    """One relation implied by eq. 3.16 and whether the returns satisfy it."""

    left: str
    relation: str  # "<" or "≈"
    right: str
    status: str  # "holds", "violated" or "not checked"
    left_value: float | None  # max (for "<") or mean (for "≈") return of the left class
    right_value: float | None  # min (for "<") or mean (for "≈") return of the right class

    @property
    def label(self) -> str:
        return f"R({self.left}) {self.relation} R({self.right})".replace("R(0)", "0")

    def as_dict(self) -> dict:
        return {**asdict(self), "label": self.label}


def check_ordering(
    returns_by_class: dict[str, list[float]], approx_rel_tol: float = 0.5
) -> list[PairCheck]:
    """All pairwise relations of eq. 3.16 for the given per-class trajectory returns."""
    if not 0.0 <= approx_rel_tol <= 1.0:
        raise ValueError(f"approx_rel_tol must lie in [0, 1], got {approx_rel_tol}")
    returns = {
        name: np.asarray(values, dtype=np.float64) for name, values in returns_by_class.items()
    }
    returns[ZERO] = np.zeros(1)
    checks: list[PairCheck] = []
    for group_a, group_b in combinations(ORDERED_GROUPS, 2):
        for left in group_a:
            for right in group_b:
                checks.append(_strict_check(left, right, returns))
    for group in ORDERED_GROUPS:
        for left, right in combinations(group, 2):
            checks.append(_approx_check(left, right, returns, approx_rel_tol))
    return checks


def _strict_check(left: str, right: str, returns: dict[str, np.ndarray]) -> PairCheck:
    left_returns, right_returns = returns.get(left), returns.get(right)
    if (
        left_returns is None
        or right_returns is None
        or not left_returns.size
        or not right_returns.size
    ):
        return PairCheck(left, "<", right, "not checked", None, None)
    worst_left, best_right = float(left_returns.max()), float(right_returns.min())
    status = "holds" if worst_left < best_right else "violated"
    return PairCheck(left, "<", right, status, worst_left, best_right)


def _approx_check(
    left: str, right: str, returns: dict[str, np.ndarray], rel_tol: float
) -> PairCheck:
    left_returns, right_returns = returns.get(left), returns.get(right)
    if (
        left_returns is None
        or right_returns is None
        or not left_returns.size
        or not right_returns.size
    ):
        return PairCheck(left, "≈", right, "not checked", None, None)
    mean_left, mean_right = float(left_returns.mean()), float(right_returns.mean())
    scale = max(abs(mean_left), abs(mean_right))
    status = "holds" if abs(mean_left - mean_right) <= rel_tol * scale else "violated"
    return PairCheck(left, "≈", right, status, mean_left, mean_right)
