"""Evaluate one checkpoint end to end: run seeded episodes, compute metrics, write the report."""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from auv_ray.envs import ENV_IDS
from auv_ray.envs.config import EPISODE_LIMIT_KEYS, default_config
from auv_ray.evaluation.checkpoints import CheckpointInfo
from auv_ray.evaluation.plots import plot_trajectory
from auv_ray.evaluation.report import (
    compute_metrics,
    write_episodes_csv,
    write_metrics_json,
    write_summary_md,
)
from auv_ray.evaluation.rollout import EpisodeRecord, run_jobs, split_jobs
from auv_ray.evaluation.stats import Estimate
from auv_ray.experiments.environments import evaluation_env_config


@dataclass(frozen=True)
class EvaluationResult:
    """Where the report went and what it says."""

    out_dir: Path
    metrics: dict[str, Estimate]
    records: list[EpisodeRecord]
    removed_training_episode_limits: dict[str, float] = field(default_factory=dict)


def default_workers() -> int:
    return max(1, min(4, os.cpu_count() or 1))


def task_episode_limits(env_id: str) -> dict[str, float] | None:
    """The episode limits of ``env_id`` as defined (auv_ray ids; None for other envs)."""
    if env_id not in ENV_IDS:
        return None
    defaults = default_config()
    return {key: defaults[key] for key in EPISODE_LIMIT_KEYS}


def evaluate_checkpoint(
    checkpoint: CheckpointInfo,
    out_dir: str | Path,
    *,
    episodes: int = 500,
    seed: int = 0,
    env_id: str | None = None,
    render: int = 4,
    num_workers: int | None = None,
    on_episodes: Callable[[list[EpisodeRecord]], None] | None = None,
) -> EvaluationResult:
    """Run ``episodes`` episodes (seeds ``seed`` .. ``seed + episodes - 1``) of ``checkpoint``'s
    policy on ``env_id`` (default: the env it trained on, same env config) and write the report
    with pictures of the first ``render`` episodes into ``out_dir``.

    The episodes run the task as defined: episode limits the checkpoint trained with
    (``max_episode_steps``, ``min_cumulative_reward``) are removed, and the report says so.
    ``on_episodes``, when given, is called with the records of each episode as it finishes (for a
    progress display); the numbers do not depend on it."""
    if episodes < 1:
        raise ValueError(f"episodes must be >= 1, got {episodes}")
    if render < 0:
        raise ValueError(f"render must be >= 0, got {render}")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    env = env_id or checkpoint.env_id
    env_config, removed = evaluation_env_config(checkpoint.env_config)
    workers = num_workers or default_workers()
    jobs = split_jobs(
        checkpoint.module_path,
        env,
        env_config,
        episodes=episodes,
        base_seed=seed,
        num_workers=workers,
        record_below=render,
        chunk_size=None if on_episodes is None else 1,
    )
    records = run_jobs(jobs, num_workers=workers, on_chunk=on_episodes)
    metrics = compute_metrics(records)
    header = {
        "checkpoint": str(checkpoint.path),
        "algorithm": checkpoint.algorithm,
        "trial": checkpoint.trial,
        "env": env,
        "env_config": env_config,
        "episode_limits": task_episode_limits(env),
        "removed_training_episode_limits": removed,
        "episodes": episodes,
        "seed": seed,
    }
    pictures = [
        plot_trajectory(r, out / "trajectories" / f"episode_{r.index:03d}.png")
        for r in records
        if r.index < render
    ]
    write_metrics_json(out / "metrics.json", metrics, header)
    write_episodes_csv(out / "episodes.csv", records)
    write_summary_md(out / "summary.md", metrics, header, pictures)
    return EvaluationResult(
        out_dir=out, metrics=metrics, records=records, removed_training_episode_limits=removed
    )
