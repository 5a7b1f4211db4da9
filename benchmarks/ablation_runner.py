"""One arm-seed of ``benchmarks/dreamer_ablation.py`` in its own process: train, evaluate on the
held-out seeds every ``--eval-every`` env steps, record the curve and an exact checkpoint; widen
a stopped run's last evaluation; what random prefill data holds."""

from __future__ import annotations

import json
import math
import os
import time
from pathlib import Path

import learning_common  # noqa: F401  (first: the process environment)
import numpy as np
from ablation_arms import (
    BASE_BUDGET,
    BASE_SWEEP,
    CURRENT,
    CURRENT_EPISODES,
    CURVE_COLUMNS,
    INT_COLUMNS,
    TASKS,
    Arm,
    Task,
)
from learning_common import (
    EVAL_SEED,
    arm_config,
    evaluation_seeds,
    read_curve,
    train_evaluate_record,
    write_curve_beside,
)

HEADING_FEATURE = 4  # dense index of the heading error to the look-ahead point, scaled by 1/π
SMALL_HEADING_RAD, LARGE_HEADING_RAD = math.pi / 4, math.pi / 2


def build_config(arm: Arm, seed: int, eval_every: int, task: Task):
    """The arm's DreamerV2 config, built as a sweep trial's (the replay in every checkpoint)."""
    return arm_config(arm.plan(task, eval_every), seed).training(store_replay_in_checkpoint=True)


def _eval_env(task: Task):
    """The task as defined, whatever the arm trains on."""
    from auv_ray.experiments.environments import create_env

    return create_env(task.env_id, task.env_config)


def _register(task: Task) -> None:
    from auv_ray.experiments.environments import register_experiment_env

    register_experiment_env(task.env_id)


def evaluate(module, env, episodes: int) -> dict:
    """Greedy stateful episodes on the held-out seeds: success flags and returns."""
    from auv_ray.evaluation.policy import greedy_episodes

    returns, successes = greedy_episodes(module, env, evaluation_seeds(episodes))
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

    torch.set_num_threads(1)
    task = TASKS[args.task]
    out = args.out / arm.name / f"seed{seed}"
    out.mkdir(parents=True, exist_ok=True)
    ray.init(num_cpus=1, include_dashboard=False, log_to_driver=False)
    _register(task)
    checkpoint = out / "checkpoint"
    interrupted_swap = checkpoint.with_name(checkpoint.name + ".old")  # see _save
    if not checkpoint.is_dir() and interrupted_swap.is_dir():
        interrupted_swap.rename(checkpoint)
    rows = read_curve(out / "curve.csv", INT_COLUMNS) if checkpoint.is_dir() else []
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
    eval_env = _eval_env(task)
    start = time.time() - (rows[-1]["wall_s"] if rows else 0.0)
    last: dict = {}  # the evaluation behind the latest row

    def make_row(result: dict) -> dict:
        env_steps = int(result["num_env_steps_total"])
        wide = env_steps >= args.env_steps or env_steps in args.wide_eval_at
        episodes = args.final_episodes if wide else args.eval_episodes
        last["evaluation"] = evaluation = evaluate(
            algo.get_module(DEFAULT_MODULE_ID), eval_env, episodes
        )
        learner = result.get("learners", {}).get(DEFAULT_MODULE_ID, {})
        return {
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

    def record(rows: list[dict]) -> None:
        print(json.dumps({"arm": arm.name, "seed": seed, **rows[-1]}), flush=True)
        fresh_curve = write_curve_beside(out / "curve.csv", rows, CURVE_COLUMNS)
        _save(algo, checkpoint)
        os.replace(fresh_curve, out / "curve.csv")  # the curve matches the save

    try:
        train_evaluate_record(
            algo, rows, make_row, record, lambda row: row["env_steps"] >= args.env_steps
        )
        summary = {
            "arm": arm.name,
            "what": arm.what,
            "task": task.env_id,
            "observation": task.env_config["observation"],
            "seed": seed,
            "base": f"{BASE_SWEEP}[{BASE_BUDGET}]",
            "changes": {**CURRENT, **arm.training},  # to the base, None: the default
            "training": arm.plan(task, args.eval_every).training,
            "training_episodes": {**CURRENT_EPISODES, **arm.episodes},
            "evaluation_seeds": [EVAL_SEED, EVAL_SEED + args.final_episodes - 1],
            **rows[-1],
            "episodes": last["evaluation"],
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

    torch.set_num_threads(1)
    task = TASKS[args.task]
    out = args.out / arm.name / f"seed{seed}"
    rows = read_curve(out / "curve.csv", INT_COLUMNS)
    if not rows or not (out / "checkpoint").is_dir():
        raise SystemExit(f"{out}: no curve.csv and checkpoint to widen")
    last = rows[-1]
    ray.init(num_cpus=1, include_dashboard=False, log_to_driver=False)
    _register(task)
    try:
        algo = Algorithm.from_checkpoint(str((out / "checkpoint").resolve()))
        counters = algo._counters
        saved_steps = counters["regular_env_steps"] + counters["prefill_env_steps"]
        if saved_steps != last["env_steps"]:
            raise SystemExit(
                f"{out}: checkpoint at {saved_steps} env steps, curve at {last['env_steps']}"
            )
        module = algo.get_module(DEFAULT_MODULE_ID)
        evaluation = evaluate(module, _eval_env(task), args.final_episodes)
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
    os.replace(write_curve_beside(out / "curve.csv", rows, CURVE_COLUMNS), out / "curve.csv")
    print(json.dumps({"arm": arm.name, "seed": seed, "widened": True, **last}), flush=True)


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
        from auv_ray.experiments.environments import create_env

        env = create_env(task.env_id, {**task.env_config, "max_episode_steps": max_episode_steps})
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
