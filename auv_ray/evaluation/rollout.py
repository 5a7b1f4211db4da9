"""Seeded evaluation episodes, in parallel when possible.

Episode ``i`` resets the env with seed ``S + i`` and reseeds the policy with it, so the numbers
depend only on ``S`` and the episode count, never on how episodes are spread over workers.
Workers are Ray tasks when Ray is running, else processes of a spawn pool; each runs contiguous
chunks of episodes and loads the RLModule once per process. Small chunks (``chunk_size``) let the
caller follow the episodes as they finish.
"""

from __future__ import annotations

import concurrent.futures
import multiprocessing
from collections.abc import Callable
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


_LOADED: dict[str, Any] = {}  # this process's policy, by module path (one at a time)


def _policy(module_path: str, action_space: Any) -> Any:
    """The policy of ``module_path``, loaded once per process; ``reset`` reseeds it per episode."""
    from auv_ray.evaluation.policy import ModulePolicy

    if module_path not in _LOADED:
        _LOADED.clear()
        _LOADED[module_path] = ModulePolicy.from_checkpoint(module_path, action_space)
    return _LOADED[module_path]


def run_job(job: EpisodeJob) -> list[EpisodeRecord]:
    """Run ``job``'s episodes in this process."""

    from auv_ray.experiments.environments import make_experiment_env
    from auv_ray.experiments.threads import limit_torch_threads

    limit_torch_threads()
    env = make_experiment_env(job.env_id, job.env_config, inject_faults=False)
    policy = _policy(job.module_path, env.action_space)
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
    chunk_size: int | None = None,
) -> list[EpisodeJob]:
    """Contiguous chunks of episode indices: one per worker, or of ``chunk_size`` episodes."""
    num_workers = max(1, min(num_workers, episodes))
    num_chunks = num_workers if chunk_size is None else -(-episodes // max(1, chunk_size))
    bounds = np.linspace(0, episodes, num_chunks + 1).round().astype(int)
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


def run_jobs(
    jobs: list[EpisodeJob],
    num_workers: int | None = None,
    on_chunk: Callable[[list[EpisodeRecord]], None] | None = None,
) -> list[EpisodeRecord]:
    """Run ``jobs`` on Ray tasks (Ray running), a spawn process pool (several workers), or here,
    at most ``num_workers`` at a time (default: all); ``on_chunk`` sees each job's records as the
    job finishes."""
    import ray

    workers = max(1, min(len(jobs), num_workers or len(jobs)))
    chunks: list[list[EpisodeRecord]] = []

    def finished(chunk: list[EpisodeRecord]) -> None:
        chunks.append(chunk)
        if on_chunk is not None:
            on_chunk(chunk)

    if ray.is_initialized():
        task = ray.remote(num_cpus=1)(run_job)
        waiting: list[EpisodeJob] = list(jobs)
        running: list[Any] = []
        while waiting or running:
            while waiting and len(running) < workers:
                running.append(task.remote(waiting.pop(0)))
            ready, running = ray.wait(running, num_returns=1)
            finished(ray.get(ready[0]))
    elif workers > 1:
        context = multiprocessing.get_context("spawn")
        with concurrent.futures.ProcessPoolExecutor(workers, mp_context=context) as pool:
            for future in concurrent.futures.as_completed([pool.submit(run_job, j) for j in jobs]):
                finished(future.result())
    else:
        for job in jobs:
            finished(run_job(job))
    return sorted((r for chunk in chunks for r in chunk), key=lambda r: r.index)
