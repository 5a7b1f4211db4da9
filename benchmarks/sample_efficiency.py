"""PPO, DreamerV2 and RLlib's DreamerV3 at equal env steps on a vessel task, evaluated on
held-out seeds.

``--algo`` (default PPO) trains with a sweep's settings (default: the ``seeds`` sweep's quick
budget, the flat vector observation on auv_ray/MovingObstacles-v0; DreamerV3: ``--sweep
contenders``), one process and one CPU per seed, optionally in another ``--lookahead-mode``. At
the iteration nearest each ``--milestones`` env-step count it runs ``--episodes`` greedy episodes
on the task as defined (and on each ``--eval-env``), with the same held-out seeds as
``dreamer_ablation.py`` (500,000 + i, never used in training), appends a row to
``<out>/<label>.csv`` (``ppo``, ``dreamerv3``, ``ppo_tangent`` ...) and writes the episodes'
outcomes (success, collision, return, cross-track error overall and near corners) to
``<out>/episodes/<label>_seed<k>_<milestone>.csv``, which ``corner_cutting.py --agents`` reads.

``--summarize`` puts the PPO rows (and all rows of each ``--contender-csv``) beside the DreamerV2
evaluations that ``dreamer_ablation.py`` ran with the same episode count (its ``--wide-eval-at``
rows and final rows) and writes ``comparison.csv``, ``comparison.md``, ``pooled.md`` (each
algorithm's seeds pooled at each milestone) and ``comparison.png`` (success with 95 % Wilson
intervals over env steps, one line per algorithm and seed). Each DreamerV2 group is
``--dreamer-dir [LABEL=]DIR`` (an arm folder of ``seed<k>/curve.csv``) or ``--dreamer-curves
LABEL=GLOB`` (curve files named ``*seed<k>.csv``, as committed); ``--ppo-csv`` takes the PPO rows
of an earlier ``comparison.csv`` instead of ``<out>/ppo.csv``::

    python benchmarks/sample_efficiency.py --out results/ppo_mo --seeds 0 1
    python benchmarks/sample_efficiency.py --out results/dv3_mo --algo dreamerv3 \\
        --sweep contenders --milestones 12000 25000
    python benchmarks/sample_efficiency.py --out results/ppo_mo --summarize \\
        --dreamer-dir results/mo/retnorm-entropy1e-2 --results-dir benchmarks/results/mo
"""

from __future__ import annotations

import argparse
import csv
import json
import logging
import time
from pathlib import Path

import learning_common  # noqa: F401  (first: the process environment)
import numpy as np
from ablation_arms import INT_COLUMNS
from learning_common import evaluation_seeds, read_curve, sampled_env_steps

COLUMNS = (
    "algorithm",
    "seed",
    "milestone",
    "env_steps",
    "episodes",
    "successes",
    "success",
    "success_ci_low",
    "success_ci_high",
    "return_mean",
    "wall_s",
)


def _evaluation_row(
    *,
    algorithm: str,
    seed: int,
    milestone: int,
    env_steps: int,
    successes: int,
    episodes: int,
    return_mean: float,
    wall_s: float,
) -> dict:
    from auv_ray.evaluation.stats import wilson_interval

    estimate = wilson_interval(successes, episodes)
    return {
        "algorithm": algorithm,
        "seed": seed,
        "milestone": milestone,
        "env_steps": env_steps,
        "episodes": episodes,
        "successes": successes,
        "success": estimate.value,
        "success_ci_low": estimate.ci_low,
        "success_ci_high": estimate.ci_high,
        "return_mean": float(return_mean),
        "wall_s": round(float(wall_s), 1),
    }


def _read_rows(path: Path) -> list[dict]:
    if not path.is_file():
        return []
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def _append_row(path: Path, row: dict) -> None:
    new = not path.is_file()
    with path.open("a", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=COLUMNS)
        if new:
            writer.writeheader()
        writer.writerow(row)


def run_label(algorithm: str, lookahead_mode: str | None) -> str:
    """``ppo``, ``dreamerv3``, ...; ``ppo_tangent`` for a run in look-ahead mode ``tangent``."""
    return algorithm if lookahead_mode is None else f"{algorithm}_{lookahead_mode}"


def contender_plan(args):
    """The trained experiment: ``--algo`` of ``--sweep[--budget]``, in ``--lookahead-mode``."""
    from learning_common import arm_plan

    overrides = {}
    if args.lookahead_mode is not None:
        overrides["env_config"] = {"lookahead_mode": args.lookahead_mode}
    return arm_plan(args.sweep, args.budget, args.algo, overrides)


def train_contender(seed: int, args) -> None:
    """Train one seed of ``--algo`` to the last milestone, evaluating at the iteration nearest
    each on ``--episodes`` held-out seeds: a row per milestone in ``<out>/<label>.csv`` (label:
    :func:`run_label`), the episodes' outcomes in ``<out>/episodes/``; with ``--eval-env`` the
    same on other envs (the same env config), ``<label>_on_<env name>`` beside them."""
    import ray
    import torch
    from learning_common import arm_config, write_episodes
    from ray.rllib.core import DEFAULT_MODULE_ID

    from auv_ray.evaluation.policy import greedy_outcomes
    from auv_ray.experiments.environments import create_env, register_experiment_env

    torch.set_num_threads(1)
    label = run_label(args.algo, args.lookahead_mode)
    rows_path = args.out / f"{label}.csv"
    done = {int(r["milestone"]) for r in _read_rows(rows_path) if int(r["seed"]) == seed}
    milestones = [m for m in sorted(args.milestones) if m not in done]
    if not milestones:
        print(f"{label} seed {seed}: every milestone already evaluated", flush=True)
        return
    if done:  # no checkpoints: a seed is trained in one go
        raise SystemExit(
            f"{label} seed {seed} has only some milestones in {rows_path}; remove them"
        )
    plan = contender_plan(args)
    eval_envs = {plan.env: label}
    for env_id in args.eval_env or []:
        eval_envs.setdefault(env_id, f"{label}_on_{env_id.split('/')[-1]}")
    ray.init(num_cpus=1, include_dashboard=False, log_to_driver=False)
    try:
        register_experiment_env(plan.env)
        algo = arm_config(plan, seed).build_algo()
        envs = {env_id: create_env(env_id, plan.env_config) for env_id in eval_envs}  # as defined
        start = time.time()
        previous = 0
        while milestones:
            result = algo.train()
            env_steps = sampled_env_steps(result)
            batch = env_steps - previous
            previous = env_steps
            if env_steps + batch / 2 < milestones[0]:
                continue
            milestone = milestones.pop(0)
            module = algo.get_module(DEFAULT_MODULE_ID)
            for env_id, name in eval_envs.items():
                outcomes = greedy_outcomes(module, envs[env_id], evaluation_seeds(args.episodes))
                episodes_csv = args.out / "episodes" / f"{name}_seed{seed}_{milestone}.csv"
                write_episodes(episodes_csv, outcomes)
                row = _evaluation_row(
                    algorithm=label,
                    seed=seed,
                    milestone=milestone,
                    env_steps=env_steps,
                    successes=sum(o.success for o in outcomes),
                    episodes=len(outcomes),
                    return_mean=np.mean([o.episode_return for o in outcomes]),
                    wall_s=time.time() - start,
                )
                _append_row(args.out / f"{name}.csv", row)
                print(json.dumps({"eval_env": env_id, **row}), flush=True)
        algo.stop()
    finally:
        ray.shutdown()


def dreamer_curves(dreamer_dir: Path) -> dict[int, list[dict]]:
    """Seed → rows of its ``seed<k>/curve.csv`` in a ``dreamer_ablation.py`` arm folder."""
    return {
        int(curve.parent.name.removeprefix("seed")): read_curve(curve, INT_COLUMNS)
        for curve in sorted(dreamer_dir.glob("seed*/curve.csv"))
    }


def committed_curves(pattern: str) -> dict[int, list[dict]]:
    """Seed → rows of curve files named ``…seed<k>.csv`` (as committed under benchmarks/)."""
    import glob
    import re

    curves = {}
    for name in sorted(glob.glob(pattern)):
        match = re.search(r"seed(\d+)\.csv$", name)
        if match is None:
            raise SystemExit(f"{name}: a committed curve's name must end in seed<k>.csv")
        curves[int(match.group(1))] = read_curve(Path(name), INT_COLUMNS)
    if not curves:
        raise SystemExit(f"no curve files match {pattern!r}")
    return curves


def _labelled(text: str, default_label: str) -> tuple[str, str]:
    label, sep, value = text.partition("=")
    return (label, value) if sep else (default_label, text)


def dreamer_rows(
    curves: dict[int, list[dict]], episodes: int, algorithm: str = "dreamerv2"
) -> list[dict]:
    """DreamerV2 evaluations with ``episodes`` episodes from :func:`dreamer_curves`."""
    return [
        _evaluation_row(
            algorithm=algorithm,
            seed=seed,
            milestone=record["env_steps"],
            env_steps=record["env_steps"],
            successes=round(record["eval_success_rate"] * episodes),
            episodes=episodes,
            return_mean=record["eval_return_mean"],
            wall_s=record["wall_s"],
        )
        for seed, records in curves.items()
        for record in records
        if record.get("eval_episodes") == episodes
    ]


def summarize(args) -> None:
    results = args.results_dir or args.out
    results.mkdir(parents=True, exist_ok=True)
    ppo_rows = _read_rows(args.ppo_csv or args.out / "ppo.csv")
    rows = [
        {k: (v if k == "algorithm" else float(v)) for k, v in r.items()}
        for r in ppo_rows
        if r["algorithm"] == "ppo"
    ]
    for path in args.contender_csv or []:  # every row: train_contender's own files
        rows += [
            {k: (v if k == "algorithm" else float(v)) for k, v in r.items()}
            for r in _read_rows(path)
        ]
    groups: dict[str, dict[int, list[dict]]] = {}
    for text in args.dreamer_dir or []:
        label, folder = _labelled(text, "dreamerv2")
        groups[label] = dreamer_curves(Path(folder))
    for text in args.dreamer_curves or []:
        label, pattern = _labelled(text, "dreamerv2")
        groups[label] = committed_curves(pattern)
    for label, curves in groups.items():
        rows += dreamer_rows(curves, args.episodes, label)
    if not rows:
        raise SystemExit(f"no evaluations under {args.out}")
    rows.sort(key=lambda r: (r["algorithm"], r["seed"], r["env_steps"]))
    with (results / "comparison.csv").open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=COLUMNS)
        writer.writeheader()
        writer.writerows(rows)
    lines = [
        "| algorithm | seed | env steps | success [95 % CI] | return "
        "| wall [min], evaluations included |",
        "|---|---|---|---|---|---|",
    ]
    lines += [
        f"| {r['algorithm']} | {int(r['seed'])} | {int(r['env_steps']):,} | {r['success']:.0%} "
        f"[{r['success_ci_low']:.0%}, {r['success_ci_high']:.0%}] ({int(r['episodes'])} ep.) | "
        f"{r['return_mean']:.0f} | {float(r['wall_s']) / 60:.1f} |"
        for r in rows
    ]
    (results / "comparison.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    pooled = pooled_lines(rows)
    (results / "pooled.md").write_text("\n".join(pooled) + "\n")
    print("\n".join(pooled))
    _plot(rows, groups, results / "comparison.png", args.title)


#: PPO's milestones land a few env steps past DreamerV2's; this many apart count as one.
MILESTONE_TOLERANCE = 2000


def pooled_lines(rows: list[dict]) -> list[str]:
    """Markdown: per algorithm and milestone, the successes of all its seeds there pooled, with
    the Wilson interval of the pooled count (only milestones that every seed reached)."""
    from auv_ray.evaluation.stats import wilson_interval

    seeds: dict[str, set] = {}
    for r in rows:
        seeds.setdefault(r["algorithm"], set()).add(int(r["seed"]))
    steps = sorted({int(r["milestone"]) for r in rows})
    centres: list[int] = []
    for step in steps:  # cluster milestones that lie within the tolerance
        if not centres or step - centres[-1] > MILESTONE_TOLERANCE:
            centres.append(step)
    lines = [
        "| algorithm | seeds | env steps | success, pooled [95 % CI] | episodes |",
        "|---|---|---|---|---|",
    ]
    for algorithm in sorted(seeds):
        for centre in centres:
            near = [
                r
                for r in rows
                if r["algorithm"] == algorithm
                and 0 <= int(r["milestone"]) - centre <= MILESTONE_TOLERANCE
            ]
            if {int(r["seed"]) for r in near} != seeds[algorithm]:
                continue
            k, n = sum(int(r["successes"]) for r in near), sum(int(r["episodes"]) for r in near)
            estimate = wilson_interval(k, n)
            low, high = (
                min(int(r["env_steps"]) for r in near),
                max(int(r["env_steps"]) for r in near),
            )
            span = f"{low:,}" if low == high else f"{low:,}–{high:,}"
            lines.append(
                f"| {algorithm} | {', '.join(str(s) for s in sorted(seeds[algorithm]))} "
                f"| {span} | {estimate.value:.1%} [{estimate.ci_low:.1%}, "
                f"{estimate.ci_high:.1%}] | {n} |"
            )
    return lines


#: Line and marker style per seed (seed modulo their number).
_STYLES = ("o-", "s--", "^:", "D-.")


#: Colour per algorithm label; other labels take the rest of matplotlib's cycle.
COLOURS = {
    "ppo": "tab:blue",
    "dreamerv2": "tab:red",
    "dreamerv2_image": "tab:orange",
    "dreamerv2_lidar": "tab:brown",
    "dreamerv3": "tab:green",
}


def _plot(
    rows: list[dict], groups: dict[str, dict[int, list[dict]]], png: Path, title: str
) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(11, 4.5))
    spare = iter(("tab:purple", "tab:olive", "tab:cyan", "tab:pink"))
    colors = {**COLOURS}
    for label in sorted({r["algorithm"] for r in rows} - set(colors)):
        colors[label] = next(spare, "k")
    for (algorithm, seed), group in _groups(rows).items():
        steps = np.array([r["env_steps"] for r in group])
        success = np.array([r["success"] for r in group])
        low = success - np.array([r["success_ci_low"] for r in group])
        high = np.array([r["success_ci_high"] for r in group]) - success
        ax.errorbar(
            steps,
            100 * success,
            yerr=100 * np.vstack([low, high]),
            fmt=_STYLES[int(seed) % len(_STYLES)],
            color=colors.get(algorithm, "k"),
            capsize=3,
            label=f"{algorithm} seed {int(seed)}",
        )
    for label, curves in groups.items():
        for seed, records in curves.items():
            ax.plot(
                [r["env_steps"] for r in records],
                [100 * r["eval_success_rate"] for r in records],
                _STYLES[seed % len(_STYLES)],
                color=colors[label],
                alpha=0.35,
                ms=3,
                lw=1,
                label=f"{label} seed {seed}, every evaluation (10 or 50 episodes)",
            )
    ax.set_title(title)
    ax.set_xlabel("env steps")
    ax.set_ylabel("success on held-out seeds [%] (95 % Wilson)")
    ax.set_ylim(-3, 103)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))  # beside the curves
    fig.tight_layout()
    fig.savefig(png, dpi=90, bbox_inches="tight")
    plt.close(fig)


def _groups(rows: list[dict]) -> dict[tuple, list[dict]]:
    groups: dict[tuple, list[dict]] = {}
    for row in rows:
        groups.setdefault((row["algorithm"], row["seed"]), []).append(row)
    return groups


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("results/sample_efficiency"))
    parser.add_argument("--sweep", default="seeds", help="sweep file whose --algo entry trains")
    parser.add_argument("--budget", default="quick")
    parser.add_argument("--algo", default="ppo", choices=("ppo", "dreamerv2", "dreamerv3"))
    parser.add_argument(
        "--lookahead-mode",
        choices=("path", "tangent"),
        help="env config lookahead_mode of training and evaluation (default: the sweep's)",
    )
    parser.add_argument(
        "--eval-env",
        action="append",
        help="evaluate on this env id too, with the same env config (repeatable)",
    )
    parser.add_argument("--seeds", type=int, nargs="*", default=[0, 1])
    parser.add_argument("--milestones", type=int, nargs="*", default=[12_000, 25_000, 50_000])
    parser.add_argument("--episodes", type=int, default=50, help="evaluation episodes")
    parser.add_argument("--summarize", action="store_true")
    parser.add_argument(
        "--dreamer-dir",
        action="append",
        help="[LABEL=]DIR: a dreamer_ablation.py arm folder (repeatable; label dreamerv2)",
    )
    parser.add_argument(
        "--dreamer-curves",
        action="append",
        help="LABEL=GLOB: committed curve files named *seed<k>.csv (repeatable)",
    )
    parser.add_argument(
        "--ppo-csv",
        type=Path,
        help="take PPO's rows from this comparison.csv (default out/ppo.csv)",
    )
    parser.add_argument(
        "--contender-csv",
        type=Path,
        action="append",
        help="all rows of this <out>/<label>.csv of a training run (repeatable), e.g. dreamerv3",
    )
    parser.add_argument("--results-dir", type=Path, help="where --summarize writes (default --out)")
    parser.add_argument(
        "--title", default="auv_ray/MovingObstacles-v0, vector observation", help="of the plot"
    )
    args = parser.parse_args()
    logging.basicConfig(level=logging.WARNING)
    args.out.mkdir(parents=True, exist_ok=True)
    if args.summarize:
        summarize(args)
        return
    for seed in args.seeds:
        train_contender(seed, args)


if __name__ == "__main__":
    main()
