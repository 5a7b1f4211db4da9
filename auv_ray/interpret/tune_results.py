"""Read a finished (or running) Ray Tune sweep from disk: one :class:`TrialCurves` per trial.

Tune writes per trial a folder holding ``progress.csv`` (one row per training iteration, the
result dict flattened with ``/``), ``result.json`` (the same, one JSON object per line) and
``params.json`` (the trial's config). The algorithm is the trainable name that starts the trial
folder name (``PPO_...``, ``DreamerV2_...``); the seed is ``params.json``'s ``seed``.
"""

from __future__ import annotations

import csv
import json
import logging
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

logger = logging.getLogger(__name__)

# Curve name -> result keys to try, in order (the platform's callbacks and RLlib's own names).
METRIC_KEYS: dict[str, tuple[str, ...]] = {
    "env_steps": ("num_env_steps_sampled_lifetime", "env_runners/num_env_steps_sampled_lifetime"),
    "success_rate": ("env_runners/success_rate", "success_rate"),
    "collision_rate": ("env_runners/collision_rate", "collision_rate"),
    "episode_return": ("env_runners/episode_return_mean", "episode_return_mean"),
    "progress": ("env_runners/progress_mean", "progress_mean"),
    "time_total_s": ("time_total_s",),
    "training_iteration": ("training_iteration",),
}


@dataclass
class TrialCurves:
    """One trial's learning curves: arrays over training iterations (NaN where not reported)."""

    name: str  # trial folder name
    path: Path
    algorithm: str
    seed: int | None
    curves: dict[str, np.ndarray]  # METRIC_KEYS names -> [I]

    @property
    def n_iterations(self) -> int:
        return len(self.curves["training_iteration"])

    def final(self, metric: str) -> float:
        """The last finite value of a curve (NaN if it never had one)."""
        values = self.curves[metric]
        finite = values[np.isfinite(values)]
        return float(finite[-1]) if finite.size else math.nan


def algorithm_from_trial_name(name: str) -> str:
    """``"PPO_auv_ray_MovingObstacles-v0_1a2b3_00000_0_seed=0_..."`` -> ``"PPO"``."""
    return name.split("_", 1)[0]


def _read_progress(path: Path) -> dict[str, list[str]]:
    with path.open(newline="") as handle:
        rows = list(csv.DictReader(handle))
    columns: dict[str, list[str]] = {}
    for row in rows:
        for key, value in row.items():
            columns.setdefault(key, []).append(value)
    return columns


def _as_float(values: list[str]) -> np.ndarray:
    out = np.full(len(values), np.nan)
    for i, value in enumerate(values):
        try:
            out[i] = float(value)
        except (TypeError, ValueError):
            pass
    return out


def load_trial(trial_dir: Path) -> TrialCurves | None:
    """A trial's curves, or None if it has not reported an iteration yet."""
    columns = _read_progress(trial_dir / "progress.csv")
    if not columns.get("training_iteration"):
        return None
    n_rows = len(columns["training_iteration"])
    curves: dict[str, np.ndarray] = {}
    for metric, keys in METRIC_KEYS.items():
        key = next((k for k in keys if k in columns), None)
        curves[metric] = _as_float(columns[key]) if key else np.full(n_rows, np.nan)
    seed = None
    params_path = trial_dir / "params.json"
    if params_path.is_file():
        try:
            seed = json.loads(params_path.read_text()).get("seed")
        except json.JSONDecodeError:
            logger.warning("unreadable params.json in %s", trial_dir)
    return TrialCurves(
        name=trial_dir.name,
        path=trial_dir,
        algorithm=algorithm_from_trial_name(trial_dir.name),
        seed=seed,
        curves=curves,
    )


def load_sweep(results_dir: str | Path) -> list[TrialCurves]:
    """Every trial with at least one reported iteration under ``results_dir`` (searched deeply)."""
    root = Path(results_dir)
    if not root.is_dir():
        raise FileNotFoundError(f"results folder does not exist: {root}")
    trials = []
    for progress in sorted(root.rglob("progress.csv")):
        if any(part.startswith("checkpoint_") for part in progress.parts):
            continue
        trial = load_trial(progress.parent)
        if trial is None:
            logger.warning("skipping %s: no iteration reported yet", progress.parent)
            continue
        trials.append(trial)
    if not trials:
        raise ValueError(f"no Tune trials (progress.csv with results) under {root}")
    return trials
