"""What the learning benchmarks share: the process environment, the held-out evaluation seeds,
the curve files, and an arm built the way ``python -m auv_ray.tune`` builds a trial.

Import it before numpy, torch or ray (``benchmarks/`` is the script's folder, so a plain
``import learning_common`` finds it): it sets the process environment on import.

- :func:`arm_plan`: an experiment of a sweep file at one budget (``resolve_sweep``) with named
  overrides merged over it the way a sweep file that ``extends`` merges (``null`` removes a key),
  so that a benchmark's settings are the sweep's, and what differs is written beside the arm.
- :func:`arm_config`: that plan built by the sweeps' own config builder
  (``auv_ray.experiments.dreamer.build_config``, ``dreamerv3.build_config``,
  ``ppo.build_config``).
- :data:`EVAL_SEED`: evaluation episode ``i`` of every benchmark uses seed ``EVAL_SEED + i``,
  seeds that training never uses (training seeds are small integers, the sweep's own final
  evaluation starts at 1 000 000).
- :func:`train_evaluate_record`: the loop of every learning curve: train one iteration, make its
  row (evaluation included), record the rows, until the row says it is the last.
- :func:`read_curve` / :func:`write_curve`: a benchmark's per-evaluation rows as CSV, replaced
  atomically so that a curve on disk always matches the checkpoint saved with it.
- :func:`write_episodes` / :func:`read_episodes`: one evaluation's episode outcomes as CSV.
- :func:`run_logged_children`: child processes side by side, each writing to its own log.
"""

from __future__ import annotations

import csv
import dataclasses
import os
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

ENVIRONMENT = {
    "OMP_NUM_THREADS": "1",  # one core per arm; oversubscribed threads slow updates 20x
    "RAY_USAGE_STATS_ENABLED": "0",
    "RAY_AUTH_MODE": "disabled",  # a local Ray per process, nothing listens beyond it
    "SDL_VIDEODRIVER": "dummy",  # pygame without a display (image observations)
}
for _name, _value in ENVIRONMENT.items():
    os.environ.setdefault(_name, _value)

EVAL_SEED = 500_000  # evaluation episode i uses seed EVAL_SEED + i


def evaluation_seeds(episodes: int) -> range:
    """The held-out seeds of ``episodes`` evaluation episodes."""
    return range(EVAL_SEED, EVAL_SEED + episodes)


def arm_plan(
    sweep: str,
    budget: str,
    algorithm: str,
    overrides: Mapping[str, Any] | None = None,
):
    """Experiment ``algorithm`` of ``sweep`` at ``budget`` with ``overrides`` merged over its
    sections (``{"training": {...}, "env_config": {...}, "training_episode_limits": {...},
    "reporting": {...}, "env": "..."}``; a ``None`` value removes the key)."""
    from auv_ray.experiments.sweeps import merge_over, resolve_sweep

    (plan,) = resolve_sweep(sweep, budget, algorithms=[algorithm]).experiments
    changes = {}
    for key, value in (overrides or {}).items():
        current = getattr(plan, key)
        changes[key] = merge_over(current, value) if isinstance(value, Mapping) else value
    return dataclasses.replace(plan, **changes)


def dreamer_reporting(eval_every: int) -> dict[str, int]:
    """A DreamerV2 benchmark's reporting: one iteration per evaluation, and the training return
    over DreamerV2's own window (its default; the sweeps' trials use 100), as the committed
    curves were recorded."""
    from auv_ray.algorithms.dreamerv2 import DreamerV2Config

    return {
        "min_sample_timesteps_per_iteration": eval_every,
        "metrics_num_episodes_for_smoothing": DreamerV2Config().metrics_num_episodes_for_smoothing,
    }


def arm_config(plan, seed: int):
    """The RLlib config of ``plan`` for training seed ``seed``, as a sweep trial gets it."""
    if plan.algorithm == "dreamerv2":
        from auv_ray.experiments import dreamer

        return dreamer.build_config(plan, seed=seed)
    if plan.algorithm == "dreamerv3":
        from auv_ray.experiments import dreamerv3

        return dreamerv3.build_config(plan, seed=seed)
    from auv_ray.experiments import ppo

    return ppo.build_config(plan, seed=seed)


def sampled_env_steps(result: Mapping[str, Any]) -> int:
    """Env steps sampled so far in an ``algo.train()`` result (DreamerV2 and PPO report them at the
    top level, RLlib's DreamerV3 under ``env_runners``)."""
    return int(
        result.get("num_env_steps_sampled_lifetime")
        or result["env_runners"]["num_env_steps_sampled_lifetime"]
    )


def run_logged_children(
    jobs: Sequence[tuple[Sequence[str], Path, str]], parallel: int
) -> list[int]:
    """Run each ``(command, log file, name)`` as a child process, ``parallel`` at a time, its
    output appended to its log; print ``name: exit <code> (<log>)`` as each ends; the exit codes
    in the order of ``jobs``."""
    import subprocess
    from concurrent.futures import ThreadPoolExecutor

    def run(job: tuple[Sequence[str], Path, str]) -> int:
        command, log, name = job
        log.parent.mkdir(parents=True, exist_ok=True)
        with log.open("a") as f:  # a resumed run adds to its log
            code = subprocess.call(list(command), stdout=f, stderr=subprocess.STDOUT)
        print(f"{name}: exit {code} ({log})", flush=True)
        return code

    with ThreadPoolExecutor(max_workers=max(1, parallel)) as pool:
        return list(pool.map(run, jobs))


def train_evaluate_record(
    algo,
    rows: list[dict[str, Any]],
    make_row: Callable[[dict[str, Any]], dict[str, Any]],
    record: Callable[[list[dict[str, Any]]], None],
    is_last: Callable[[dict[str, Any]], bool],
) -> list[dict[str, Any]]:
    """Until ``is_last(row)``: ``algo.train()``, ``make_row(result)`` (evaluating as it likes),
    append it to ``rows`` (those of a resumed run included) and ``record(rows)``; returns them."""
    while True:
        row = make_row(algo.train())
        rows.append(row)
        record(rows)
        if is_last(row):
            return rows


def read_curve(path: Path, int_columns: Iterable[str] = ()) -> list[dict[str, Any]]:
    """The rows of a curve CSV (``int_columns`` as int, the rest float); [] if absent."""
    if not path.is_file():
        return []
    ints = set(int_columns)
    with path.open(newline="") as f:
        return [
            {k: (int(v) if k in ints else float(v)) for k, v in row.items() if v != ""}
            for row in csv.DictReader(f)
        ]


def write_curve_beside(path: Path, rows: Sequence[Mapping[str, Any]], columns: Sequence[str]):
    """Write ``rows`` to ``<path>.tmp`` and return it; ``os.replace`` it over ``path`` once what
    it must match (a checkpoint) is saved."""
    fresh = path.with_name(path.name + ".tmp")
    with fresh.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(columns))
        writer.writeheader()
        writer.writerows(rows)
    return fresh


def write_curve(path: Path, rows: Sequence[Mapping[str, Any]], columns: Sequence[str]) -> None:
    """Replace the curve at ``path`` with ``rows`` in one step."""
    os.replace(write_curve_beside(path, rows, columns), path)


#: The ``EpisodeOutcome`` fields an episodes CSV keeps, one row per evaluated episode.
EPISODE_COLUMNS = (
    "success",
    "collision",
    "episode_return",
    "length",
    "mean_cross_track_error_m",
    "mean_cross_track_error_near_corners_m",
)


def write_episodes(path: Path, outcomes: Sequence[Any]) -> None:
    """``outcomes`` (``EpisodeOutcome``) as ``path``, one row each."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=EPISODE_COLUMNS)
        writer.writeheader()
        writer.writerows({k: getattr(o, k) for k in EPISODE_COLUMNS} for o in outcomes)


def read_episodes(path: Path) -> list[Any]:
    """The ``EpisodeOutcome`` rows of :func:`write_episodes` (progress not kept: NaN)."""
    import math

    from auv_ray.envs.episode_metrics import EpisodeOutcome

    flags, ints = {"success", "collision"}, {"length"}
    with path.open(newline="") as f:
        return [
            EpisodeOutcome(
                progress=math.nan,
                **{
                    k: (v == "True" if k in flags else int(v) if k in ints else float(v))
                    for k, v in row.items()
                },
            )
            for row in csv.DictReader(f)
        ]
