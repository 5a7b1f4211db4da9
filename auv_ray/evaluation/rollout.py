"""Seeded evaluation episodes, in parallel when possible.

Episode ``i`` resets the env with seed ``S + i`` and reseeds the policy with it, so the numbers
depend only on ``S`` and the episode count, never on how episodes are spread over workers.
Workers are Ray tasks when Ray is running, else processes of a spawn pool (each loads the
RLModule once and runs a contiguous chunk of episodes).
"""

from __future__ import annotations

import concurrent.futures
import multiprocessing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from auv_ray.envs.episode_metrics import EpisodeOutcome, EpisodeTally


@dataclass
class EpisodeRecord:
    """One evaluation episode: its outcome, and for the first few the geometry to draw it."""

    index: int
    seed: int
    outcome: EpisodeOutcome
    track_m: np.ndarray | None = None  # [T+1, 2] own positions, NED [m]
    scene: Any = None  # the env's final Scene (path, obstacles), when recorded
    terminal_info: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class EpisodeJob:
    """What one worker runs: episodes ``indices`` of an evaluation."""

    module_path: str
    env_id: str
    env_config: dict[str, Any]
    base_seed: int
    indices: tuple[int, ...]
    record_below: int  # episodes with index < this keep their track and scene


def _scene_of(env) -> Any:
    """The env's latest Scene snapshot (AUVEnv keeps it after every step); None for other envs."""
    return getattr(env.unwrapped, "scene", None)


def run_job(job: EpisodeJob) -> list[EpisodeRecord]:
    """Run ``job``'s episodes in this process."""

    from auv_ray.evaluation.policy import ModulePolicy
    from auv_ray.experiments.environments import make_experiment_env
    from auv_ray.experiments.threads import limit_torch_threads

    limit_torch_threads()
    env = make_experiment_env(job.env_id, job.env_config, inject_faults=False)
    policy = ModulePolicy.from_checkpoint(job.module_path, env.action_space)
    records = []
    for index in job.indices:
        seed = job.base_seed + index
        obs, info = env.reset(seed=seed)
        policy.reset(seed)
        record = index < job.record_below
        track = [np.asarray(info["state"][:2], dtype=float)] if record and "state" in info else []
        tally = EpisodeTally()
        done = False
        while not done:
            obs, reward, terminated, truncated, info = env.step(policy.act(obs))
            tally.add_step(info, float(reward))
            if record and "state" in info:
                track.append(np.asarray(info["state"][:2], dtype=float))
            done = terminated or truncated
        records.append(
            EpisodeRecord(
                index=index,
                seed=seed,
                outcome=tally.outcome(),
                track_m=np.stack(track) if track else None,
                scene=_scene_of(env) if record else None,
                terminal_info={"terminated": bool(terminated), "truncated": bool(truncated)},
            )
        )
    env.close()
    return records


def split_jobs(
    module_path: str | Path,
    env_id: str,
    env_config: dict[str, Any],
    *,
    episodes: int,
    base_seed: int,
    num_workers: int,
    record_below: int,
) -> list[EpisodeJob]:
    """Contiguous chunks of episode indices, one per worker."""
    num_workers = max(1, min(num_workers, episodes))
    bounds = np.linspace(0, episodes, num_workers + 1).round().astype(int)
    return [
        EpisodeJob(
            str(module_path),
            env_id,
            dict(env_config),
            base_seed,
            tuple(range(lo, hi)),
            record_below,
        )
        for lo, hi in zip(bounds[:-1], bounds[1:], strict=True)
        if hi > lo
    ]


def run_jobs(jobs: list[EpisodeJob]) -> list[EpisodeRecord]:
    """Run ``jobs`` on Ray tasks (Ray running), a spawn process pool (several jobs), or here."""
    import ray

    if ray.is_initialized():
        task = ray.remote(num_cpus=1)(run_job)
        chunks = ray.get([task.remote(job) for job in jobs])
    elif len(jobs) > 1:
        context = multiprocessing.get_context("spawn")
        with concurrent.futures.ProcessPoolExecutor(len(jobs), mp_context=context) as pool:
            chunks = list(pool.map(run_job, jobs))
    else:
        chunks = [run_job(job) for job in jobs]
    return sorted((r for chunk in chunks for r in chunk), key=lambda r: r.index)
