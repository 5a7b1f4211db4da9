"""Our DreamerV2 against RLlib's DreamerV3 on Pendulum-v1, a task nobody here wrote: equal env
steps, equal training ratio, the same greedy evaluation on the same held-out seeds.

``--algo dreamerv2`` is the DreamerV2 of ``dreamer_learning.py``'s Pendulum record (``small``,
B 16 x L 32, DMC-proprio settings); ``--algo dreamerv3`` is RLlib's own ``DreamerV3Config`` as the
``contenders`` sweep's quick budget sets it (XS, B 16 x T 64, RLlib's hyperparameters), on
Pendulum's own 200-step episodes. Both replay ``--training-ratio`` steps per env step (each its
``training_ratio``; DreamerV3 with fragments of B x T / ratio steps, what RLlib 2.60 keeps: see
``auv_ray.experiments.dreamerv3``).
The default 64 is what a CPU pays for DreamerV3 (about 5 s per XS update, 80 min per seed for 15 k
env steps; RLlib's own 1024 is one update per env step, 21 h): DreamerV2 learnt Pendulum after
about 1,600 updates in ``dreamer_learning.py``'s record (ratio ~100), which ratio 64 reaches at
14 k env steps; at ratio 32 it was at −761 after 15 k (876 updates).

Each algorithm-seed trains in its own process (one CPU) and every ``--eval-every`` env steps runs
``--eval-episodes`` greedy episodes with seeds 10,000 + i (``dreamer_learning.EVALUATION_SEED``;
training envs are seeded from the training seed 0, 1, 2 ...), appending a row to
``<out>/<label>_seed<k>.csv`` (label ``dreamerv2_ratio64`` ...). A seed is trained in one go
(RLlib's DreamerV3 keeps no replay in its checkpoints); a finished seed is skipped.

``--summarize`` writes ``summary.csv`` and ``summary.md`` (per label the mean greedy return at each
``--milestones`` env-step count per seed and over the seeds, and when each seed first passed
the −400 target) and ``curves.png``::

    python benchmarks/pendulum_peers.py --out results/pendulum --algo dreamerv2 --seeds 0 1 2
    python benchmarks/pendulum_peers.py --out results/pendulum --algo dreamerv3 --seeds 0 1 2
    python benchmarks/pendulum_peers.py --out results/pendulum --summarize \\
        --results-dir benchmarks/results/pendulum_peers
"""

from __future__ import annotations

import argparse
import csv
import json
import logging
import math
import re
import sys
import time
from pathlib import Path

import learning_common  # noqa: F401  (first: the process environment, before numpy)

# isort: split
import numpy as np
from dreamer_learning import EVALUATION_SEED
from dreamer_learning import TASKS as LEARNING_TASKS
from learning_common import (
    arm_config,
    arm_plan,
    read_curve,
    run_logged_children,
    sampled_env_steps,
    train_evaluate_record,
    write_curve,
)

ENV_ID = "Pendulum-v1"
PENDULUM = LEARNING_TASKS["pendulum"]
TARGET_RETURN = PENDULUM["target"][1]  # mean greedy return above which Pendulum counts as learnt
ALGORITHMS = ("dreamerv2", "dreamerv3")
COLUMNS = ("env_steps", "wall_s", "updates", "eval_episodes", "eval_return_mean")
INT_COLUMNS = ("env_steps", "updates", "eval_episodes")


def label(algorithm: str, training_ratio: int) -> str:
    return f"{algorithm}_ratio{training_ratio}"


def dv3_fragment_length(training: dict, training_ratio: int) -> int:
    """The fragment length at which RLlib 2.60's DreamerV3 keeps ``training_ratio``: one B x T
    update per fragment (``auv_ray.experiments.dreamerv3.trial_errors``)."""
    replayed = int(training["batch_size_B"]) * int(training["batch_length_T"])
    if training_ratio <= 0 or replayed % training_ratio:
        raise SystemExit(
            f"--training-ratio {training_ratio} must divide DreamerV3's B x T = {replayed}: "
            f"RLlib 2.60's DreamerV3 trains whole batches after every sampled fragment"
        )
    return replayed // training_ratio


def plan_for(algorithm: str, training_ratio: int, eval_every: int):
    """The experiment of ``algorithm`` on Pendulum-v1 at ``training_ratio``, as a sweep trial."""
    env = {
        "env": ENV_ID,
        "env_config": PENDULUM["env_config"],
        "training_episode_limits": {"max_episode_steps": None},  # Pendulum's own 200 steps
    }
    if algorithm == "dreamerv2":
        from dreamer_learning import BASE_BUDGET, BASE_SWEEP

        return arm_plan(
            BASE_SWEEP,
            BASE_BUDGET,
            "dreamerv2",
            {
                **env,
                "training": {
                    **PENDULUM["training"],
                    "training_ratio": training_ratio,
                    "train_every": None,
                },
                "reporting": learning_common.dreamer_reporting(eval_every),
            },
        )
    base = arm_plan("contenders", "quick", "dreamerv3")
    fragment = dv3_fragment_length(base.training, training_ratio)
    return arm_plan(
        "contenders",
        "quick",
        "dreamerv3",
        {
            **env,
            "training": {"training_ratio": training_ratio},
            "env_runners": {"rollout_fragment_length": fragment},
            "reporting": {"min_sample_timesteps_per_iteration": eval_every},
        },
    )


def curve_path(out: Path, algorithm: str, training_ratio: int, seed: int) -> Path:
    return out / f"{label(algorithm, training_ratio)}_seed{seed}.csv"


def train_seed(seed: int, args) -> None:
    """Train one seed of ``--algo`` to ``--env-steps``, evaluating after every iteration."""
    import gymnasium as gym
    import ray
    import torch
    from ray.rllib.core import DEFAULT_MODULE_ID

    from auv_ray.evaluation.policy import greedy_episodes

    torch.set_num_threads(1)
    path = curve_path(args.out, args.algo, args.training_ratio, seed)
    rows = read_curve(path, INT_COLUMNS) if path.is_file() else []
    if rows and rows[-1]["env_steps"] >= args.env_steps:
        print(f"{path.name}: already at {rows[-1]['env_steps']} env steps", flush=True)
        return
    if rows:
        raise SystemExit(f"{path}: stopped at {rows[-1]['env_steps']} env steps; remove it")
    plan = plan_for(args.algo, args.training_ratio, args.eval_every)
    eval_env = gym.make(ENV_ID)
    seeds = range(EVALUATION_SEED, EVALUATION_SEED + args.eval_episodes)
    ray.init(num_cpus=1, include_dashboard=False, log_to_driver=False)
    try:
        algo = arm_config(plan, seed).build_algo()
        start = time.time()

        def make_row(result: dict) -> dict:
            returns, _ = greedy_episodes(algo.get_module(DEFAULT_MODULE_ID), eval_env, seeds)
            return {
                "env_steps": sampled_env_steps(result),
                "wall_s": round(time.time() - start, 1),
                "updates": _updates(result),
                "eval_episodes": len(returns),
                "eval_return_mean": float(np.mean(returns)),
            }

        def record(rows: list[dict]) -> None:
            write_curve(path, rows, COLUMNS)
            print(json.dumps({"curve": path.name, **rows[-1]}), flush=True)

        train_evaluate_record(
            algo, rows, make_row, record, lambda row: row["env_steps"] >= args.env_steps
        )
        algo.stop()
    finally:
        ray.shutdown()


def _updates(result: dict) -> int:
    """Gradient updates so far (DreamerV2's counter, or RLlib's DreamerV3's grad updates)."""
    return int(result.get("num_updates_lifetime", result.get("num_grad_updates_lifetime", 0)))


def _train_all(args) -> None:
    """One child process per seed, ``--parallel`` at a time, each logging to its curve's .log."""
    args.out.mkdir(parents=True, exist_ok=True)
    jobs = [
        (
            [
                sys.executable,
                __file__,
                "--child",
                str(seed),
                *("--out", str(args.out), "--algo", args.algo),
                *("--training-ratio", str(args.training_ratio)),
                *("--env-steps", str(args.env_steps), "--eval-every", str(args.eval_every)),
                *("--eval-episodes", str(args.eval_episodes)),
            ],
            curve_path(args.out, args.algo, args.training_ratio, seed).with_suffix(".log"),
            f"{args.algo} seed {seed}",
        )
        for seed in args.seeds
    ]
    if any(run_logged_children(jobs, args.parallel)):
        raise SystemExit(1)


def curves(out: Path) -> dict[str, dict[int, list[dict]]]:
    """Label → seed → rows of every ``<label>_seed<k>.csv`` under ``out``."""
    found: dict[str, dict[int, list[dict]]] = {}
    for path in sorted(out.glob("*_seed*.csv")):
        match = re.fullmatch(r"(.+)_seed(\d+)\.csv", path.name)
        if match is None:
            continue
        found.setdefault(match.group(1), {})[int(match.group(2))] = read_curve(path, INT_COLUMNS)
    return found


def return_at(rows: list[dict], env_steps: int) -> float:
    """The evaluation nearest ``env_steps`` at or before it (NaN if none is within 10 %)."""
    before = [r for r in rows if r["env_steps"] <= env_steps * 1.1]
    if not before or before[-1]["env_steps"] < env_steps * 0.9:
        return math.nan
    return float(before[-1]["eval_return_mean"])


def first_pass(rows: list[dict], threshold: float = TARGET_RETURN) -> int | None:
    """Env steps of the first evaluation whose mean return is above ``threshold``."""
    return next((r["env_steps"] for r in rows if r["eval_return_mean"] > threshold), None)


def summary_rows(found: dict, milestones: list[int]) -> list[dict]:
    """Per label and seed (and ``mean`` over the seeds): return at each milestone, first pass."""
    rows = []
    for name, by_seed in sorted(found.items()):
        per_seed = []
        for seed, records in sorted(by_seed.items()):
            row = {"label": name, "seed": str(seed)}
            row |= {f"return_{m}": return_at(records, m) for m in milestones}
            row["first_above_target"] = first_pass(records)
            row["wall_min"] = records[-1]["wall_s"] / 60 if records else math.nan
            per_seed.append(row)
        mean = {"label": name, "seed": "mean"}
        mean |= {
            f"return_{m}": float(np.mean([r[f"return_{m}"] for r in per_seed])) for m in milestones
        }
        passes = [r["first_above_target"] for r in per_seed]
        mean["first_above_target"] = None if None in passes else float(np.mean(passes))
        mean["wall_min"] = float(np.mean([r["wall_min"] for r in per_seed]))
        rows += per_seed + [mean]
    return rows


def markdown(rows: list[dict], milestones: list[int]) -> list[str]:
    lines = [
        "| algorithm | seed | "
        + " | ".join(f"return at {m:,}" for m in milestones)
        + f" | first above {TARGET_RETURN:g} [env steps] | wall [min] |",
        "|---|---|" + "---|" * len(milestones) + "---|---|",
    ]
    for r in rows:
        passed = r["first_above_target"]
        returns = " | ".join(
            "–" if math.isnan(r[f"return_{m}"]) else f"{r[f'return_{m}']:.0f}" for m in milestones
        )
        bold = "**" if r["seed"] == "mean" else ""
        lines.append(
            f"| {r['label']} | {bold}{r['seed']}{bold} | {returns} | "
            f"{'not yet' if passed is None else f'{passed:,.0f}'} | {r['wall_min']:.0f} |"
        )
    return lines


def summarize(args) -> None:
    found = curves(args.out)
    if not found:
        raise SystemExit(f"no <label>_seed<k>.csv curves under {args.out}")
    results = args.results_dir or args.out
    results.mkdir(parents=True, exist_ok=True)
    rows = summary_rows(found, args.milestones)
    with (results / "summary.csv").open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    lines = markdown(rows, args.milestones)
    (results / "summary.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    if results != args.out:  # the curves themselves, as committed
        for name, by_seed in found.items():
            for seed, records in by_seed.items():
                write_curve(results / f"{name}_seed{seed}.csv", records, COLUMNS)
    _plot(found, results / "curves.png")


def _plot(found: dict, png: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    colours = {"dreamerv2": "tab:red", "dreamerv3": "tab:green"}
    styles = ("o-", "s--", "^:", "D-.")
    fig, ax = plt.subplots(figsize=(8, 4))
    for name, by_seed in sorted(found.items()):
        colour = colours.get(name.split("_")[0], "k")
        for seed, records in sorted(by_seed.items()):
            ax.plot(
                [r["env_steps"] for r in records],
                [r["eval_return_mean"] for r in records],
                styles[seed % len(styles)],
                color=colour,
                alpha=0.45,
                ms=3,
                lw=1,
                label=f"{name} seed {seed}",
            )
        steps = [[r["env_steps"] for r in records] for records in by_seed.values()]
        if len(by_seed) > 1 and all(s == steps[0] for s in steps):  # evaluated at the same steps
            mean = np.mean([[r["eval_return_mean"] for r in rs] for rs in by_seed.values()], axis=0)
            ax.plot(steps[0], mean, "-", color=colour, lw=2.5, label=f"{name}, mean of the seeds")
    ax.axhline(TARGET_RETURN, color="k", ls="--", lw=1, label=f"{TARGET_RETURN:g}")
    ax.set_xlabel("env steps")
    ax.set_ylabel("greedy return, held-out episodes")
    ax.set_title(f"{ENV_ID}: our DreamerV2 and RLlib's DreamerV3 at equal training ratio")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    fig.savefig(png, dpi=90, bbox_inches="tight")
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("results/pendulum_peers"))
    parser.add_argument("--algo", choices=ALGORITHMS, default="dreamerv2")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    parser.add_argument("--training-ratio", type=int, default=64)
    parser.add_argument("--env-steps", type=int, default=15_000)
    parser.add_argument("--eval-every", type=int, default=1000, help="env steps per iteration")
    parser.add_argument("--eval-episodes", type=int, default=10)
    parser.add_argument("--parallel", type=int, default=2, help="seeds trained at once")
    parser.add_argument("--summarize", action="store_true")
    parser.add_argument("--milestones", type=int, nargs="+", default=[5000, 10_000, 15_000])
    parser.add_argument("--results-dir", type=Path, help="where --summarize writes (default --out)")
    parser.add_argument("--child", type=int, metavar="SEED", help=argparse.SUPPRESS)
    args = parser.parse_args()
    logging.basicConfig(level=logging.WARNING)
    if args.summarize:
        summarize(args)
    elif args.child is not None:
        train_seed(args.child, args)
    else:
        _train_all(args)


if __name__ == "__main__":
    main()
