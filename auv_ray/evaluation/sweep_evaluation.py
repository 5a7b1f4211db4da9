"""The evaluation that ends a sweep: each trial's best checkpoint on held-out seeded episodes.

``evaluate_experiment(plan, exp)`` evaluates every trial of one experiment with
``exp.evaluation_episodes`` episodes into ``<experiment>/evaluation/<trial>/`` (the report of
``python -m auv_ray.evaluate``). Episode ``i`` uses seed ``EVALUATION_SEED + i``, far from the
training seeds ``0 .. N-1``, and every trial sees the same episodes.
"""

from __future__ import annotations

from pathlib import Path

from auv_ray.evaluation.checkpoints import find_checkpoints
from auv_ray.evaluation.evaluator import evaluate_checkpoint
from auv_ray.evaluation.sweep_reports import EVALUATION_DIR
from auv_ray.experiments.recorded_plan import experiment_path
from auv_ray.experiments.sweeps import ExperimentPlan, SweepPlan

EVALUATION_SEED = 1_000_000


def evaluate_experiment(plan: SweepPlan, exp: ExperimentPlan) -> list[Path]:
    """Evaluate every trial's best checkpoint; returns the new report folders. Trials that
    already have a report (a resumed, finished sweep) are not evaluated again; nothing is
    evaluated for ``evaluation_episodes: 0`` or remote storage."""
    if exp.evaluation_episodes == 0 or "://" in plan.storage_path:
        return []
    folder = Path(experiment_path(plan, exp))
    reports = []
    for info in find_checkpoints(folder, trials="all"):
        out = folder / EVALUATION_DIR / info.trial
        if (out / "metrics.json").is_file():
            continue
        evaluate_checkpoint(info, out, episodes=exp.evaluation_episodes, seed=EVALUATION_SEED)
        reports.append(out)
    return reports
