"""The evaluation reports a sweep leaves behind, read back for comparisons and summaries.

The sweep's final evaluation (``auv_ray.evaluation.sweep_evaluation``) writes, per trial,
``<experiment>/evaluation/<trial>/episodes.csv`` (one row per held-out episode) next to the
trial folder ``<experiment>/<trial>/``. :func:`trial_evaluation` reads one back;
:func:`pooled_evaluation` pools the episodes of several trials (seeds): success and collision
rates with Wilson intervals over episodes, the mean return with a Student-t interval.
"""

from __future__ import annotations

import csv
import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from auv_ray.evaluation.stats import Estimate, mean_estimate, rate_estimate

EVALUATION_DIR = "evaluation"


@dataclass(frozen=True)
class TrialEvaluation:
    """The held-out episodes of one trial's best checkpoint."""

    trial: str
    successes: tuple[bool, ...]
    collisions: tuple[bool, ...]
    returns: tuple[float, ...]
    first_seed: int

    @property
    def episodes(self) -> int:
        return len(self.successes)


def evaluation_dir(trial_dir: Path) -> Path:
    """Where the sweep's evaluation of the trial at ``trial_dir`` is written."""
    return trial_dir.parent / EVALUATION_DIR / trial_dir.name


def trial_evaluation(trial_dir: Path) -> TrialEvaluation | None:
    """The trial's evaluation episodes, or None when the sweep evaluated none."""
    folder = evaluation_dir(trial_dir)
    episodes_csv = folder / "episodes.csv"
    if not episodes_csv.is_file():
        return None
    with episodes_csv.open(newline="") as handle:
        rows = list(csv.DictReader(handle))
    if not rows:
        return None
    metrics_json = folder / "metrics.json"
    seed = json.loads(metrics_json.read_text()).get("seed", 0) if metrics_json.is_file() else 0
    return TrialEvaluation(
        trial=trial_dir.name,
        successes=tuple(row["success"] == "1" for row in rows),
        collisions=tuple(row["collision"] == "1" for row in rows),
        returns=tuple(float(row["episode_return"]) for row in rows),
        first_seed=int(seed),
    )


def pooled_evaluation(evaluations: Sequence[TrialEvaluation]) -> dict[str, Estimate]:
    """Success and collision rates (Wilson) and the mean return (Student-t) over all episodes."""
    return {
        "success_rate": rate_estimate([s for e in evaluations for s in e.successes]),
        "collision_rate": rate_estimate([c for e in evaluations for c in e.collisions]),
        "episode_return": mean_estimate([r for e in evaluations for r in e.returns]),
    }
