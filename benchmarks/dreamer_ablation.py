"""Which settings let DreamerV2 learn the vessel tasks: arms side by side, one budget.

Every arm trains DreamerV2 (``small`` model, one process and one CPU per arm) on ``--task``:
``path_following`` (auv_ray/PathFollowing-v0, the 7 dense features) or ``moving_obstacles``
(auv_ray/MovingObstacles-v0, the flat vector observation PPO gets: dense + pooled rangefinder),
for the same number of env steps (prefill included) and the same training seeds, and is evaluated
greedily every ``--eval-every`` env steps on held-out seeds (``EVAL_SEED`` + i, never used in
training) on the task as defined (2000-step limit, −2000 return threshold), whatever the arm's
training episodes were. Per evaluation it logs, besides success and return:

* the actor's entropy per action dimension on replay states (−1.58 nats is a dimension pinned to
  a bound at ``min_std``: a saturated actor);
* the mean thrust fraction (a0 + 1)/2 of the greedy action on replay states whose heading error
  to the look-ahead point is small (|χ| < 45°) and large (|χ| > 90°).

Usage::

    python benchmarks/dreamer_ablation.py --out results/ablation --parallel 2          # all arms
    python benchmarks/dreamer_ablation.py --out results/ablation --arms current probe  # some
    python benchmarks/dreamer_ablation.py --out results/ablation --resume              # skip done
    python benchmarks/dreamer_ablation.py --out results/ablation --resume --widen-last  # stopped
    python benchmarks/dreamer_ablation.py --prefill-stats                                # data
    python benchmarks/dreamer_ablation.py --task moving_obstacles --out results/mo \\
        --arms retnorm-entropy1e-2 --seeds 0 1 --env-steps 49000 --wide-eval-at 11010 25010
    python benchmarks/dreamer_ablation.py --out results/ablation --summarize \\
        --results-dir benchmarks/results/dreamer_ablation                              # table + PNG

An arm-seed is done when ``<out>/<arm>/seed<k>/final.json`` records at least ``--env-steps``;
``--resume`` skips those. After every evaluation the arm-seed saves an exact checkpoint (replay
included) to ``<out>/<arm>/seed<k>/checkpoint``; a child that finds one goes on from it, so an
interrupted run, or a finished one given a larger ``--env-steps``, continues where it stopped.
Evaluations at the env steps listed in ``--wide-eval-at`` (and the last one) use
``--final-episodes`` episodes instead of ``--eval-episodes``.
"""

from __future__ import annotations

import argparse
import csv
import functools
import json
import logging
import math
import os
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
os.environ.setdefault("RAY_AUTH_MODE", "disabled")
os.environ.setdefault("SDL_VIDEODRIVER", "dummy")

import numpy as np  # noqa: E402


@dataclass(frozen=True)
class Task:
    env_id: str
    env_config: dict  # the observation; the task itself is as registered

    @property
    def train_env(self) -> str:
        """The id under which the training env (with the arm's episode limits) is registered."""
        return f"{self.env_id}-ablation-train"


TASKS = {
    "path_following": Task("auv_ray/PathFollowing-v0", {"observation": {"image": False}}),
    "moving_obstacles": Task(
        "auv_ray/MovingObstacles-v0",
        {"observation": {"image": False, "lidar": False, "vector": True}},
    ),
    # The thesis configuration: the 64x64 RGB ego image + the 7 dense features.
    "moving_obstacles_image": Task(
        "auv_ray/MovingObstacles-v0",
        {"observation": {"image": True, "lidar": False, "vector": False}},
    ),
    # Thesis §7.2.1: the full rangefinder (closeness and two velocities per ray, 3 x 256) + dense.
    "moving_obstacles_lidar": Task(
        "auv_ray/MovingObstacles-v0",
        {"observation": {"image": False, "lidar": True, "vector": False}},
    ),
}
EVAL_SEED = 500_000  # evaluation episode i uses seed EVAL_SEED + i
HEADING_FEATURE = 4  # dense index of the heading error to the look-ahead point, scaled by 1/π
SMALL_HEADING_RAD, LARGE_HEADING_RAD = math.pi / 4, math.pi / 2

#: The settings with which DreamerV2 idled (benchmarks/dreamer_learning.py before the fix).
CURRENT = {
    "model_size": "small",
    "batch_size_B": 16,
    "batch_length_L": 32,
    "horizon_H": 15,
    "reward_transform": "tanh",
    "actor_entropy": 1e-4,
    "world_model_lr": 3e-4,
    "actor_lr": 8e-5,
    "critic_lr": 8e-5,
    "gamma": 0.995,
    "prefill_steps": 5000,
    "train_every": 10,
    "pretrain_updates": 0,
}
#: The five changes of the first probe, as (training settings, training-env settings).
PROBE_TRAINING = {"actor_entropy": 3e-3, "train_every": 5, "prefill_steps": 3000, "gamma": 0.99}
PROBE_EPISODES = {"max_episode_steps": 300}


@dataclass(frozen=True)
class Arm:
    name: str
    what: str
    training: dict = field(default_factory=dict)  # over CURRENT
    episodes: dict = field(default_factory=dict)  # training env only


def _probe(name: str, what: str, training=None, episodes=None, drop=()) -> Arm:
    t = {**PROBE_TRAINING, **(training or {})}
    e = {**PROBE_EPISODES, **(episodes or {})}
    for key in drop:
        t.pop(key, None)
        e.pop(key, None)
    return Arm(name, what, t, e)


#: In order of importance: the first seven name which of the probe's changes matter.
ARMS = (
    Arm("current", "the shipped settings that idled"),
    _probe("probe", "the five changes together"),
    _probe(
        "probe-no-cap", "probe without the 300-step training episodes", drop=["max_episode_steps"]
    ),
    _probe("probe-no-entropy", "probe with actor_entropy 1e-4", drop=["actor_entropy"]),
    _probe("probe-no-every5", "probe with an update every 10 env steps", drop=["train_every"]),
    _probe("probe-no-prefill", "probe with prefill 5000", drop=["prefill_steps"]),
    _probe("probe-no-gamma", "probe with gamma 0.995", drop=["gamma"]),
    _probe(
        "probe-retnorm", "probe + DreamerV3 return normalisation", {"return_normalization": True}
    ),
    Arm(
        "current-retnorm",
        "current + DreamerV3 return normalisation",
        {"return_normalization": True},
    ),
    _probe(
        "probe-pretrain",
        "probe + pretrain 100 + an update every 3",
        {"pretrain_updates": 100, "train_every": 3},
    ),
    _probe("probe-reinforce", "probe with actor_grad reinforce", {"actor_grad": "reinforce"}),
    _probe("probe-both", "probe with actor_grad both (mix 0.1)", {"actor_grad": "both"}),
    _probe("probe-noise", "probe + expl_noise 0.3", {"expl_noise": 0.3}),
    _probe(
        "retnorm-entropy1e-2",
        "probe + return normalisation + actor_entropy 1e-2",
        {"return_normalization": True, "actor_entropy": 1e-2},
    ),
    _probe(
        "retnorm-entropy1e-2-width64",
        "retnorm-entropy1e-2 with every width 64 instead of 200 (3x cheaper updates)",
        {
            "return_normalization": True,
            "actor_entropy": 1e-2,
            "model_overrides": {
                key: 64
                for key in (
                    "deter",
                    "hidden",
                    "mlp_units",
                    "head_units",
                    "actor_units",
                    "critic_units",
                )
            },
        },
    ),
    _probe(
        "retnorm-entropy1e-2-bf16",
        "retnorm-entropy1e-2 with bfloat16 mixed precision (matrix products in bfloat16)",
        {"return_normalization": True, "actor_entropy": 1e-2, "precision": "bfloat16"},
    ),
    _probe(
        "retnorm-entropy1e-2-bf16-kl0.1",
        "retnorm-entropy1e-2-bf16 with KL scale 0.1 (official Atari) instead of 1.0 (DMC): a "
        "small, low-contrast obstacle is worth a few nats of reconstruction, about what encoding "
        "it costs at scale 1.0",
        {
            "return_normalization": True,
            "actor_entropy": 1e-2,
            "precision": "bfloat16",
            "kl_scale": 0.1,
            "replay_capacity": 200_000,  # 2.5 GB of image rows, not the default 12.3 GB
        },
    ),
    _probe(
        "retnorm-both",
        "probe + return normalisation + actor_grad both (mix 0.1)",
        {"return_normalization": True, "actor_grad": "both"},
    ),
    _probe(
        "retnorm-reinforce",
        "probe + return normalisation + actor_grad reinforce",
        {"return_normalization": True, "actor_grad": "reinforce"},
    ),
    _probe(
        "retnorm-horizon30",
        "probe + return normalisation + imagination horizon 30",
        {"return_normalization": True, "horizon_H": 30},
    ),
    _probe(
        "retnorm-entropy1e-2-horizon30",
        "probe + return normalisation + actor_entropy 1e-2 + horizon 30",
        {"return_normalization": True, "actor_entropy": 1e-2, "horizon_H": 30},
    ),
    _probe(
        "probe-threshold",
        "probe, training episodes end below return −300 instead of at 300 steps",
        episodes={"min_cumulative_reward": -300.0},
        drop=["max_episode_steps"],
    ),
)
ARMS_BY_NAME = {arm.name: arm for arm in ARMS}

CURVE_COLUMNS = (
    "env_steps",
    "wall_s",
    "updates",
    "eval_episodes",
    "eval_success_rate",
    "eval_return_mean",
    "entropy_dim0",
    "entropy_dim1",
    "thrust_small_heading",
    "thrust_large_heading",
    "train_episode_return_mean",
    "wm_loss",
)
INT_COLUMNS = ("env_steps", "updates", "eval_episodes")
#: The four panels of curves.png.
CURVE_KEYS = ("eval_success_rate", "eval_return_mean", "thrust_small_heading", "entropy_dim0")
CURVE_TITLES = (
    "greedy success, held-out seeds",
    "greedy return",
    "greedy thrust fraction on replay states facing the path (|χ| < 45°)",
    "actor entropy of the thrust dimension (−1.58: pinned to a bound)",
)


# ---------------------------------------------------------------------- one arm (subprocess)
def _make_env(env_id: str, env_config: dict):
    import gymnasium as gym

    import auv_ray.envs  # noqa: F401  (registers the auv_ray/* ids)

    return gym.make(env_id, config=dict(env_config))


def build_config(arm: Arm, seed: int, eval_every: int, task: Task):
    from auv_ray.algorithms.dreamerv2 import DreamerV2Config
    from auv_ray.experiments.exact_resume import ExactResumeEnvRunner

    training = {**CURRENT, **arm.training}
    return (
        DreamerV2Config()
        .environment(task.train_env, env_config={**task.env_config, **arm.episodes})
        .env_runners(
            num_env_runners=0,
            num_envs_per_env_runner=1,
            rollout_fragment_length=10,
            env_runner_cls=ExactResumeEnvRunner,  # envs and generators in the checkpoint
        )
        .training(**training, store_replay_in_checkpoint=True)
        .reporting(min_sample_timesteps_per_iteration=eval_every)
        .debugging(seed=seed)
    )


def evaluate(module, env, episodes: int) -> dict:
    """Greedy stateful episodes on seeds EVAL_SEED + i: success flags and returns."""
    from auv_ray.evaluation.policy import greedy_episodes

    returns, successes = greedy_episodes(module, env, range(EVAL_SEED, EVAL_SEED + episodes))
    return {"returns": returns, "successes": successes}


def replay_diagnostics(algo, num_windows: int = 32, length: int = 32) -> dict:
    """Actor entropy per action dim and mean greedy thrust by heading error, on replay states.

    Uses its own generators (replay index stream and latent sampling) so that the training
    run is not perturbed.
    """
    import torch
    from ray.rllib.core import DEFAULT_MODULE_ID

    replay = algo.replay_buffer
    saved = replay._rng.bit_generator.state
    try:
        sample = replay.sample(num_windows, length)
    finally:
        replay._rng.bit_generator.state = saved
    model = algo.learner_group._learner.module[DEFAULT_MODULE_ID].unwrapped().model
    generator = torch.Generator().manual_seed(0)
    with torch.no_grad():
        if isinstance(sample["obs"], dict):
            obs = {k: torch.as_tensor(v) for k, v in sample["obs"].items()}
            dense = sample["obs"]["dense"]
        else:  # the flat vector observation: the dense features come first
            obs = model._obs_dict(torch.as_tensor(sample["obs"]))
            dense = sample["obs"]
        post = model.world_model.observe(
            obs,
            torch.as_tensor(sample["prev_actions"]),
            torch.as_tensor(sample["is_first"]),
            generator=generator,
        )
        dist = model.actor.dist(model.actor(post["features"]))
        entropy = dist.entropy_per_dim().flatten(0, 1).mean(0).numpy()
        thrust = ((dist.mode()[..., 0] + 1.0) / 2.0).flatten().numpy()
    heading = np.abs(dense[..., HEADING_FEATURE].reshape(-1) * math.pi)
    small, large = heading < SMALL_HEADING_RAD, heading > LARGE_HEADING_RAD
    return {
        "entropy_dim0": float(entropy[0]),
        "entropy_dim1": float(entropy[1]),
        "thrust_small_heading": float(thrust[small].mean()) if small.any() else math.nan,
        "thrust_large_heading": float(thrust[large].mean()) if large.any() else math.nan,
    }


def run_arm(arm: Arm, seed: int, args) -> None:
    import ray
    import torch
    from ray.rllib.core import DEFAULT_MODULE_ID
    from ray.tune import register_env

    torch.set_num_threads(1)
    task = TASKS[args.task]
    out = args.out / arm.name / f"seed{seed}"
    out.mkdir(parents=True, exist_ok=True)
    ray.init(num_cpus=1, include_dashboard=False, log_to_driver=False)
    register_env(task.train_env, functools.partial(_make_env, task.env_id))
    checkpoint = out / "checkpoint"
    interrupted_swap = checkpoint.with_name(checkpoint.name + ".old")  # see _save
    if not checkpoint.is_dir() and interrupted_swap.is_dir():
        interrupted_swap.rename(checkpoint)
    rows = read_curve(out / "curve.csv") if checkpoint.is_dir() else []
    if rows and rows[-1]["env_steps"] >= args.env_steps:
        print(f"{arm.name} seed {seed}: already at {rows[-1]['env_steps']} env steps", flush=True)
        ray.shutdown()
        return
    if rows:
        from ray.rllib.algorithms.algorithm import Algorithm

        algo = Algorithm.from_checkpoint(str(checkpoint.resolve()))
        print(f"{arm.name} seed {seed}: resumed at {rows[-1]['env_steps']} env steps", flush=True)
    else:
        algo = build_config(arm, seed, args.eval_every, task).build_algo()
    # The task as defined, whatever the arm trains on.
    eval_env = _make_env(task.env_id, task.env_config)
    start = time.time() - (rows[-1]["wall_s"] if rows else 0.0)
    try:
        while True:
            result = algo.train()
            env_steps = int(result["num_env_steps_total"])
            module = algo.get_module(DEFAULT_MODULE_ID)
            final = env_steps >= args.env_steps
            wide = final or env_steps in args.wide_eval_at
            episodes = args.final_episodes if wide else args.eval_episodes
            evaluation = evaluate(module, eval_env, episodes)
            learner = result.get("learners", {}).get(DEFAULT_MODULE_ID, {})
            row = {
                "env_steps": env_steps,
                "wall_s": round(time.time() - start, 1),
                "updates": int(result["num_updates_lifetime"]),
                "eval_episodes": episodes,
                "eval_success_rate": float(np.mean(evaluation["successes"])),
                "eval_return_mean": float(np.mean(evaluation["returns"])),
                **replay_diagnostics(algo),
                "train_episode_return_mean": float(
                    result["env_runners"].get("episode_return_mean", math.nan)
                ),
                "wm_loss": float(learner.get("wm/loss", math.nan)),
            }
            rows.append(row)
            print(json.dumps({"arm": arm.name, "seed": seed, **row}), flush=True)
            fresh_curve = _write_curve_beside(out / "curve.csv", rows)
            _save(algo, checkpoint)
            os.replace(fresh_curve, out / "curve.csv")  # the curve matches the save
            if final:
                break
        summary = {
            "arm": arm.name,
            "what": arm.what,
            "task": task.env_id,
            "observation": task.env_config["observation"],
            "seed": seed,
            "training": {**CURRENT, **arm.training},
            "training_episodes": arm.episodes,
            "evaluation_seeds": [EVAL_SEED, EVAL_SEED + args.final_episodes - 1],
            **rows[-1],
            "episodes": evaluation,
        }
        (out / "final.json").write_text(json.dumps(summary, indent=1))
    finally:
        algo.stop()
        ray.shutdown()


def widen_last_evaluation(arm: Arm, seed: int, args) -> None:
    """Evaluate the saved checkpoint of an arm-seed on ``--final-episodes`` episodes and put that
    in place of its last curve row's evaluation (same policy, same env steps, more episodes; the
    first ``eval_episodes`` seeds are the same, so their outcomes are checked to repeat)."""
    import ray
    import torch
    from ray.rllib.algorithms.algorithm import Algorithm
    from ray.rllib.core import DEFAULT_MODULE_ID
    from ray.tune import register_env

    torch.set_num_threads(1)
    task = TASKS[args.task]
    out = args.out / arm.name / f"seed{seed}"
    rows = read_curve(out / "curve.csv")
    if not rows or not (out / "checkpoint").is_dir():
        raise SystemExit(f"{out}: no curve.csv and checkpoint to widen")
    last = rows[-1]
    ray.init(num_cpus=1, include_dashboard=False, log_to_driver=False)
    register_env(task.train_env, functools.partial(_make_env, task.env_id))
    try:
        algo = Algorithm.from_checkpoint(str((out / "checkpoint").resolve()))
        counters = algo._counters
        saved_steps = counters["regular_env_steps"] + counters["prefill_env_steps"]
        if saved_steps != last["env_steps"]:
            raise SystemExit(
                f"{out}: checkpoint at {saved_steps} env steps, curve at {last['env_steps']}"
            )
        module = algo.get_module(DEFAULT_MODULE_ID)
        evaluation = evaluate(module, _make_env(task.env_id, task.env_config), args.final_episodes)
        algo.stop()
    finally:
        ray.shutdown()
    last.setdefault("eval_episodes", args.eval_episodes)  # curves written before the column
    first = np.mean(evaluation["successes"][: last["eval_episodes"]])
    if first != last["eval_success_rate"]:
        raise SystemExit(
            f"{out}: the first {last['eval_episodes']} episodes gave {first:.2f}, the curve "
            f"{last['eval_success_rate']:.2f}: the evaluation does not repeat"
        )
    last["eval_episodes"] = args.final_episodes
    last["eval_success_rate"] = float(np.mean(evaluation["successes"]))
    last["eval_return_mean"] = float(np.mean(evaluation["returns"]))
    os.replace(_write_curve_beside(out / "curve.csv", rows), out / "curve.csv")
    print(json.dumps({"arm": arm.name, "seed": seed, "widened": True, **last}), flush=True)


def _write_curve_beside(path: Path, rows: list[dict]) -> Path:
    """Write ``rows`` to ``<path>.tmp`` (the caller moves it over ``path``) and return it."""
    fresh = path.with_name(path.name + ".tmp")
    with fresh.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=CURVE_COLUMNS)
        writer.writeheader()
        writer.writerows(rows)
    return fresh


def read_curve(path: Path) -> list[dict]:
    """Rows of an arm-seed's ``curve.csv`` (counts as int, the rest float); [] if absent."""
    if not path.is_file():
        return []
    with path.open(newline="") as f:
        return [
            {k: (int(v) if k in INT_COLUMNS else float(v)) for k, v in row.items() if v != ""}
            for row in csv.DictReader(f)
        ]


def _save(algo, checkpoint: Path) -> None:
    """Replace ``checkpoint`` with the algorithm's state; an interrupted save leaves the old."""
    import shutil

    fresh = checkpoint.with_name(checkpoint.name + ".new")
    shutil.rmtree(fresh, ignore_errors=True)
    algo.save_to_path(str(fresh.resolve()))
    old = checkpoint.with_name(checkpoint.name + ".old")
    shutil.rmtree(old, ignore_errors=True)
    if checkpoint.exists():
        checkpoint.rename(old)
    fresh.rename(checkpoint)
    shutil.rmtree(old, ignore_errors=True)


def prefill_statistics(replicates: int = 10) -> None:
    """What random prefill data holds: episodes started and the share of states facing the
    path, for the shipped prefill (5000 steps, 2000-step episodes) and the fix (3000, 300)."""
    for steps, max_episode_steps in ((5000, 2000), (3000, 300)):
        task = TASKS["path_following"]
        env = _make_env(task.env_id, {**task.env_config, "max_episode_steps": max_episode_steps})
        episodes, within_90, within_45 = [], [], []
        for rep in range(replicates):
            rng = np.random.default_rng(rep)
            obs, _ = env.reset(seed=EVAL_SEED - 1000 * (rep + 1))  # never an evaluation seed
            count, heading = 1, []
            for _ in range(steps):
                heading.append(abs(float(obs["dense"][HEADING_FEATURE])) * math.pi)
                action = rng.uniform(-1.0, 1.0, 2).astype(np.float32)
                obs, _, terminated, truncated, _ = env.step(action)
                if terminated or truncated:
                    obs, _ = env.reset(seed=EVAL_SEED - 1000 * (rep + 1) + count)
                    count += 1
            heading_rad = np.asarray(heading)
            episodes.append(count)
            within_90.append(float(np.mean(heading_rad < LARGE_HEADING_RAD)))
            within_45.append(float(np.mean(heading_rad < SMALL_HEADING_RAD)))
        print(
            f"prefill {steps} random steps, {max_episode_steps}-step episodes, {replicates} "
            f"draws: {np.mean(episodes):.1f} episodes; |heading error| < 90°: "
            f"{np.mean(within_90):.1%} of states (min {min(within_90):.1%}, max "
            f"{max(within_90):.1%}); < 45°: {np.mean(within_45):.1%}"
        )


# ---------------------------------------------------------------------- driver
def _finished(folder: Path, env_steps: int) -> bool:
    final = folder / "final.json"
    return final.exists() and json.loads(final.read_text())["env_steps"] >= env_steps


def _launch(arm: str, seed: int, args) -> int:
    log = args.out / arm / f"seed{seed}" / "log.txt"
    log.parent.mkdir(parents=True, exist_ok=True)
    cmd = [
        sys.executable,
        __file__,
        "--child",
        arm,
        str(seed),
        "--out",
        str(args.out),
        "--env-steps",
        str(args.env_steps),
        "--eval-every",
        str(args.eval_every),
        "--eval-episodes",
        str(args.eval_episodes),
        "--final-episodes",
        str(args.final_episodes),
        "--task",
        args.task,
        "--wide-eval-at",
        *map(str, args.wide_eval_at),
        *(["--widen-last"] if args.widen_last else []),
    ]
    with log.open("a") as f:  # a resumed or widened run adds to the log
        code = subprocess.call(cmd, stdout=f, stderr=subprocess.STDOUT)
    print(f"{arm} seed {seed}: exit {code} ({log})", flush=True)
    return code


def summarize(args) -> None:
    """``ablation.csv`` / ``ablation.md`` (one row per arm-seed) and ``curves.png``."""
    from auv_ray.evaluation.stats import wilson_interval

    results = args.results_dir or args.out
    results.mkdir(parents=True, exist_ok=True)
    rows = []
    for arm in ARMS:
        for final in sorted((args.out / arm.name).glob("seed*/final.json")):
            data = json.loads(final.read_text())
            successes = int(sum(data["episodes"]["successes"]))
            n = len(data["episodes"]["successes"])
            interval = wilson_interval(successes, n)
            low, high = interval.ci_low, interval.ci_high
            rows.append(
                {
                    "arm": arm.name,
                    "seed": data["seed"],
                    "env_steps": data["env_steps"],
                    "updates": data["updates"],
                    "success": successes / n,
                    "success_ci_low": low,
                    "success_ci_high": high,
                    "episodes": n,
                    "return_mean": data["eval_return_mean"],
                    "entropy_dim0": data["entropy_dim0"],
                    "entropy_dim1": data["entropy_dim1"],
                    "thrust_small_heading": data["thrust_small_heading"],
                    "thrust_large_heading": data["thrust_large_heading"],
                    "wall_min": data["wall_s"] / 60.0,
                    "what": arm.what,
                }
            )
    if not rows:
        raise SystemExit(f"no finished arms under {args.out}")
    with (results / "ablation.csv").open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    header = (
        "| arm | seed | success [95 % CI] | return | entropy a0 / a1 | thrust χ < 45° / > 90° "
        "| env steps | updates | wall [min] |\n|---|---|---|---|---|---|---|---|---|\n"
    )
    lines = [
        f"| {r['arm']} | {r['seed']} | {r['success']:.0%} [{r['success_ci_low']:.0%}, "
        f"{r['success_ci_high']:.0%}] ({r['episodes']} ep.) | {r['return_mean']:.0f} | "
        f"{r['entropy_dim0']:.2f} / {r['entropy_dim1']:.2f} | "
        f"{r['thrust_small_heading']:.2f} / {r['thrust_large_heading']:.2f} | "
        f"{r['env_steps']} | {r['updates']} | {r['wall_min']:.1f} |"
        for r in rows
    ]
    (results / "ablation.md").write_text(header + "\n".join(lines) + "\n")
    print(header + "\n".join(lines))
    _plot_curves(args.out, results / "curves.png")


def _plot_curves(out: Path, png: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(14, 8), sharex=True)
    cycle = plt.get_cmap("tab20").colors  # one colour per arm, line style per seed
    for index, arm in enumerate(ARMS):
        color = cycle[index % len(cycle)]
        for curve in sorted((out / arm.name).glob("seed*/curve.csv")):
            with curve.open() as f:
                data = list(csv.DictReader(f))
            if not data:
                continue
            seed = int(curve.parent.name.removeprefix("seed"))
            steps = [int(r["env_steps"]) for r in data]
            style = ("o-", "s--", "^:")[seed % 3]
            label = f"{arm.name} seed {seed}"
            for ax, key in zip(axes.flat, CURVE_KEYS, strict=True):
                values = [float(r[key]) for r in data]
                ax.plot(steps, values, style, color=color, ms=3, lw=1, label=label)
    for ax, title in zip(axes.flat, CURVE_TITLES, strict=True):
        ax.set_title(title)
    for ax in axes[1]:
        ax.set_xlabel("env steps (prefill included)")
    axes[1, 1].axhline(-1.577, color="k", ls="--", lw=1)
    axes[0, 1].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0))
    fig.tight_layout()
    fig.savefig(png, dpi=90)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("results/dreamer_ablation"))
    parser.add_argument("--arms", nargs="*", choices=sorted(ARMS_BY_NAME), help="default: all")
    parser.add_argument("--seeds", type=int, nargs="*", default=[0])
    parser.add_argument("--env-steps", type=int, default=6000, help="per arm, prefill included")
    parser.add_argument("--eval-every", type=int, default=1000)
    parser.add_argument("--eval-episodes", type=int, default=5)
    parser.add_argument("--final-episodes", type=int, default=20)
    parser.add_argument("--task", choices=sorted(TASKS), default="path_following")
    parser.add_argument(
        "--wide-eval-at",
        type=int,
        nargs="*",
        default=[],
        help="env steps whose evaluation also uses --final-episodes episodes",
    )
    parser.add_argument("--parallel", type=int, default=2, help="arms trained at once")
    parser.add_argument("--resume", action="store_true", help="skip arm-seeds already finished")
    parser.add_argument(
        "--widen-last",
        action="store_true",
        help="re-evaluate each arm-seed's checkpoint on --final-episodes episodes, in place of "
        "its last curve row's evaluation (for runs stopped before --env-steps)",
    )
    parser.add_argument("--summarize", action="store_true")
    parser.add_argument("--prefill-stats", action="store_true", help="what prefill data holds")
    parser.add_argument("--results-dir", type=Path, help="where --summarize writes (default --out)")
    parser.add_argument("--child", nargs=2, metavar=("ARM", "SEED"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    logging.basicConfig(level=logging.WARNING)
    if args.child:
        child = widen_last_evaluation if args.widen_last else run_arm
        child(ARMS_BY_NAME[args.child[0]], int(args.child[1]), args)
        return
    if args.summarize:
        summarize(args)
        return
    if args.prefill_stats:
        prefill_statistics()
        return
    jobs = [
        (arm, seed)
        for arm in (args.arms or [a.name for a in ARMS])
        for seed in args.seeds
        if not (args.resume and _finished(args.out / arm / f"seed{seed}", args.env_steps))
    ]
    existing = [j for j in jobs if (args.out / j[0] / f"seed{j[1]}" / "final.json").exists()]
    if args.resume:
        existing = []  # unfinished or extended: their children go on from the checkpoint
    if existing:
        raise SystemExit(
            f"{len(existing)} arm-seeds already finished under {args.out}; "
            "pass --resume to skip them"
        )
    with ThreadPoolExecutor(max_workers=max(1, args.parallel)) as pool:
        codes = list(pool.map(lambda job: _launch(job[0], job[1], args), jobs))
    failed = [job for job, code in zip(jobs, codes, strict=True) if code]
    if failed:
        raise SystemExit(f"failed arm-seeds: {failed}")


if __name__ == "__main__":
    main()
