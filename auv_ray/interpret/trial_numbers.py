"""The numbers a report shows for one trial: its held-out evaluation where the sweep made one,
else its last training means, and which of the two they are.

Every per-trial table (``python -m auv_ray.compare``, the sweep's closing summary) reads them
from :func:`trial_numbers`, so that the rule is written once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from auv_ray.evaluation.stats import Estimate
from auv_ray.evaluation.sweep_reports import TrialEvaluation, pooled_evaluation, trial_evaluation
from auv_ray.interpret.tune_results import TrialCurves

EVALUATION, TRAINING = "evaluation", "training"
METRICS = ("success_rate", "collision_rate", "episode_return")


@dataclass(frozen=True)
class TrialNumbers:
    """Success, collision and return of one trial, and where they come from."""

    source: str  # EVALUATION or TRAINING
    success_rate: Estimate
    collision_rate: Estimate
    episode_return: Estimate
    evaluation: TrialEvaluation | None  # the held-out episodes behind them, if any

    @property
    def label(self) -> str:
        """What the numbers are, for a table's *numbers* column."""
        return numbers_label(None if self.evaluation is None else self.evaluation.episodes)


def numbers_label(evaluation_episodes: int | None) -> str:
    """A *numbers* column's text: the held-out episodes behind the numbers, or training means."""
    if evaluation_episodes is None:
        return "training means"
    return f"evaluation, {evaluation_episodes} held-out episodes"


def training_value(value: float) -> Estimate:
    """A training mean as an estimate without an interval (one value of one trial)."""
    return Estimate(value, math.nan, math.nan, int(math.isfinite(value)), "training mean")


def trial_numbers(trial: TrialCurves) -> TrialNumbers:
    """The trial's evaluation on held-out seeds (Wilson intervals over its episodes) if the sweep
    evaluated it, else its last reported training means."""
    evaluation = trial_evaluation(trial.path)
    if evaluation is not None:
        return TrialNumbers(EVALUATION, **pooled_evaluation([evaluation]), evaluation=evaluation)
    finals = {metric: training_value(trial.final(metric)) for metric in METRICS}
    return TrialNumbers(TRAINING, **finals, evaluation=None)
