"""DreamerV2 learning curves on Pendulum-v1 (vector obs) and auv_ray/PathFollowing-v0 (dense obs).

Trains ``DreamerV2`` (embedded local Ray, no remote EnvRunners) and every ``--eval-every`` env
steps runs ``--eval-episodes`` greedy episodes with the trained RLModule (stateful inference,
actor mode), then appends a row to ``<out>/<task>.csv`` and redraws ``<out>/<task>.png``::

    python benchmarks/dreamer_learning.py --task pendulum --out results/learning --max-minutes 60

Printed per evaluation: env steps (prefill included), wall time, evaluation mean return, success
rate (PathFollowing: goal reached without collision) and the world-model loss. At the end it
prints after how many env steps the target was first passed (Pendulum: mean return > −400;
PathFollowing: success rate >= 90 %), or where the curve stands.
"""

from __future__ import annotations

import argparse
import logging
import math
import time
from pathlib import Path

import learning_common  # noqa: F401  (first: the process environment, before numpy)

# isort: split
import gymnasium as gym
import numpy as np
import ray
from learning_common import (
    arm_config,
    arm_plan,
    dreamer_reporting,
    train_evaluate_record,
    write_curve,
)
from ray.rllib.core import DEFAULT_MODULE_ID

from auv_ray.algorithms.dreamerv2 import DreamerV2Config
from auv_ray.experiments.environments import create_env, register_experiment_env
from auv_ray.experiments.threads import limit_torch_threads

PATH_FOLLOWING = "auv_ray/PathFollowing-v0"
#: Both tasks start from this sweep's DreamerV2 (tune_configs/blocks/dreamerv2_cpu.yaml, entropy
#: 3e-3) and state what differs; the model size, batch shape and update schedule come from the
#: command line. ``None`` removes a setting (the DreamerV2 default).
BASE_SWEEP, BASE_BUDGET = "path_following", "quick"
AS_RECORDED = {"return_normalization": None, "replay_capacity": None}  # when the curves were made
EVALUATION_SEED = 10_000  # this check's evaluation episode i uses seed 10 000 + i

#: Per task: env id, env config, the changes to the base, target (metric, threshold).
TASKS = {
    "pendulum": {
        "env": "Pendulum-v1",
        "env_config": {"observation": None},  # Pendulum takes no config
        # DMC-proprio style (official configs.yaml): identity rewards (Pendulum's −16..0 would
        # saturate under tanh), entropy 1e-4, lrs 3e-4 / 8e-5 / 8e-5, prefill 1000, an update
        # every 5 steps; Pendulum's own 200-step episodes.
        "training": {
            **AS_RECORDED,
            "reward_transform": "identity",
            "actor_entropy": 1e-4,
            "prefill_steps": 1000,
        },
        "training_episode_limits": {"max_episode_steps": None},
        "target": ("eval_return_mean", -400.0),
    },
    "path_following": {
        "env": PATH_FOLLOWING,
        "env_config": {"observation": {"image": False, "lidar": False, "vector": False}},
        # the base as it is: 300-step training episodes (evaluation keeps 2000), entropy 3e-3,
        # γ 0.99, prefill 3000, on the 7 dense features
        "training": dict(AS_RECORDED),
        "training_episode_limits": {},
        "target": ("eval_success_rate", 0.9),
    },
}

COLUMNS = (
    "env_steps",
    "wall_s",
    "updates",
    "eval_return_mean",
    "eval_success_rate",
    "train_return_mean",
    "wm_loss",
    "actor_entropy",
)


def build_config(task: dict, args) -> DreamerV2Config:
    """The task's DreamerV2, built as a sweep trial's, with the command line's shape."""
    training = {
        **task["training"],
        "model_size": args.size,
        "batch_size_B": args.batch_size,
        "batch_length_L": args.batch_length,
        "train_every": args.train_every,
    }
    overrides = {
        "env": task["env"],
        "env_config": task["env_config"],
        "training": training,
        "training_episode_limits": task["training_episode_limits"],
        "reporting": dreamer_reporting(args.eval_every),
    }
    plan = arm_plan(BASE_SWEEP, BASE_BUDGET, "dreamerv2", overrides)
    return arm_config(plan, args.seed)


def evaluate(module, env: gym.Env, episodes: int, seed: int) -> tuple[float, float]:
    """Greedy stateful rollouts as ``python -m auv_ray.evaluate`` acts: (mean return, success)."""
    from auv_ray.evaluation.policy import greedy_episodes

    returns, successes = greedy_episodes(module, env, range(seed, seed + episodes))
    return float(np.mean(returns)), float(np.mean(successes))


def plot(rows: list[dict], path: Path, title: str, target: tuple[str, float]) -> None:
    """The curve of the task's target metric (with its threshold) beside the training return."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    metric, threshold = target
    steps = [r["env_steps"] for r in rows]
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.5))
    axes[0].plot(steps, [r["eval_return_mean"] for r in rows], "o-", label="eval (greedy)")
    axes[0].plot(steps, [r["train_return_mean"] for r in rows], ".-", alpha=0.6, label="train")
    axes[0].set_xlabel("env steps")
    axes[0].set_ylabel("mean return")
    axes[1].set_xlabel("env steps")
    if metric == "eval_return_mean":
        axes[0].axhline(threshold, color="k", ls="--", lw=1, label=f"target {threshold:g}")
        axes[1].plot(steps, [r["wm_loss"] for r in rows], "o-")
        axes[1].set_ylabel("world-model loss")
    else:
        axes[1].plot(steps, [r[metric] for r in rows], "o-")
        axes[1].axhline(threshold, color="k", ls="--", lw=1)
        axes[1].set_ylabel(metric.removeprefix("eval_").replace("_", " "))
        axes[1].set_ylim(-0.05, 1.05)
    axes[0].legend()
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", choices=sorted(TASKS), required=True)
    parser.add_argument("--out", type=Path, default=Path("results/dreamer_learning"))
    parser.add_argument("--size", default="small", choices=("nano", "small", "thesis"))
    parser.add_argument("--batch-size", type=int, default=16)
    parser.add_argument("--batch-length", type=int, default=50)
    parser.add_argument("--train-every", type=int, default=5)
    parser.add_argument(
        "--eval-every", type=int, default=1000, help="env steps between evaluations"
    )
    parser.add_argument("--eval-episodes", type=int, default=5)
    parser.add_argument("--max-env-steps", type=int, default=100_000)
    parser.add_argument("--max-minutes", type=float, default=60.0)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    limit_torch_threads()

    task = TASKS[args.task]
    args.out.mkdir(parents=True, exist_ok=True)
    csv_path, png_path = args.out / f"{args.task}.csv", args.out / f"{args.task}.png"
    ray.init(num_cpus=2, include_dashboard=False)
    register_experiment_env(task["env"])
    algo = build_config(task, args).build_algo()
    eval_env = (
        create_env(task["env"], task["env_config"])
        if task["env"] == PATH_FOLLOWING
        else gym.make(task["env"])
    )
    metric, threshold = task["target"]
    rows, first_pass, start = [], None, time.time()
    title = f"DreamerV2 {args.size} on {task['env']} (B={args.batch_size}, L={args.batch_length})"

    def make_row(result: dict) -> dict:
        eval_return, success = evaluate(
            algo.get_module(DEFAULT_MODULE_ID), eval_env, args.eval_episodes, EVALUATION_SEED
        )
        learner = result.get("learners", {}).get(DEFAULT_MODULE_ID, {})
        return {
            "env_steps": int(result["num_env_steps_total"]),
            "wall_s": round(time.time() - start, 1),
            "updates": int(result["num_updates_lifetime"]),
            "eval_return_mean": eval_return,
            "eval_success_rate": success,
            "train_return_mean": float(result["env_runners"].get("episode_return_mean", math.nan)),
            "wm_loss": float(learner.get("wm/loss", math.nan)),
            "actor_entropy": float(learner.get("actor/entropy", math.nan)),
        }

    def record(rows: list[dict]) -> None:
        nonlocal first_pass
        row = rows[-1]
        print(
            " ".join(
                f"{k}={row[k]:.4g}" if isinstance(row[k], float) else f"{k}={row[k]}"
                for k in COLUMNS
            ),
            flush=True,
        )
        write_curve(csv_path, rows, COLUMNS)
        plot(rows, png_path, title, (metric, threshold))
        if first_pass is None and row[metric] >= threshold:
            first_pass = row["env_steps"]
            print(
                f"TARGET {metric} >= {threshold} first passed at {first_pass} env steps", flush=True
            )

    def is_last(row: dict) -> bool:
        return row["env_steps"] >= args.max_env_steps or time.time() - start > 60 * args.max_minutes

    try:
        train_evaluate_record(algo, rows, make_row, record, is_last)
    finally:
        algo.stop()
        ray.shutdown()
    best = max(r[metric] for r in rows)
    status = (
        f"first passed at {first_pass} env steps"
        if first_pass is not None
        else f"not reached; best {best:.3g}, last {rows[-1][metric]:.3g}"
    )
    print(
        f"SUMMARY {args.task}: {metric} >= {threshold}: {status} "
        f"({rows[-1]['env_steps']} env steps, {rows[-1]['wall_s']:.0f} s)",
        flush=True,
    )


if __name__ == "__main__":
    main()
