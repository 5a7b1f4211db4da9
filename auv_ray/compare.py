"""Compare algorithms over a finished sweep: ``python -m auv_ray.compare RESULTS_DIR [--out DIR]``.

Reads every Tune trial under ``RESULTS_DIR`` (``progress.csv``/``params.json``, see
``auv_ray.interpret.tune_results``) and writes under ``--out``:

- ``learning_curves.png``: success rate, collision rate and episode return against env steps, one
  line per algorithm (mean across seeds on a common env-step grid, shaded min–max across seeds),
  with the published numbers as labelled reference lines: Brudeli 2023 (DreamerV2, 76.8 % success
  and 22.4 % collisions after 1.3 M steps, 500 evaluation episodes) and Meyer et al. (PPO, 84–100 %
  success, static obstacles only). They are the papers' numbers, not this sweep's.
- ``comparison.md`` / ``comparison.json``: final numbers per algorithm and per trial (seed,
  iterations, env steps, wall time). Where the sweep evaluated its trials' best checkpoints on
  held-out seeds (``evaluation_episodes``), success, collision and return are those evaluations:
  rates pooled over all episodes of the algorithm's trials with Wilson intervals, the mean return
  with a t-interval over episodes. Otherwise they are the training metrics (each trial's last
  reported value, the env runners' running mean over their last episodes) with 95 % t-intervals
  across seeds. The tables say which numbers they show.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import warnings
from collections import defaultdict
from pathlib import Path
from typing import Any

import numpy as np

from auv_ray.evaluation.stats import Estimate
from auv_ray.evaluation.sweep_reports import TrialEvaluation, pooled_evaluation, trial_evaluation
from auv_ray.interpret.tune_results import TrialCurves, load_sweep

FINAL_METRICS = ("success_rate", "collision_rate", "episode_return")
RATE_METRICS = ("success_rate", "collision_rate")
CURVE_PANELS = (
    ("success_rate", "success rate"),
    ("collision_rate", "collision rate"),
    ("episode_return", "episode return (raw)"),
)
PUBLISHED: dict[str, dict[str, Any]] = {
    "thesis_dreamerv2": {
        "label": "published: Brudeli 2023 DreamerV2 at 1.3 M steps",
        "success_rate": 0.768,
        "collision_rate": 0.224,
        "env_steps": 1_300_000,
    },
    "meyer_ppo": {
        "label": "published: Meyer et al. PPO, static obstacles",
        "success_rate_range": (0.84, 1.0),
    },
}
GRID_POINTS = 100
SHOWN = {
    "evaluation": "evaluation on held-out seeds",
    "training": "training means",
}


def mean_ci95(values: list[float]) -> tuple[float, float, float]:
    """Mean and 95 % Student-t interval across seeds (the evaluation package's estimate)."""
    from auv_ray.evaluation.stats import mean_estimate

    estimate = mean_estimate(values)
    return estimate.value, estimate.ci_low, estimate.ci_high


def group_by_algorithm(trials: list[TrialCurves]) -> dict[str, list[TrialCurves]]:
    groups: dict[str, list[TrialCurves]] = defaultdict(list)
    for trial in trials:
        groups[trial.algorithm].append(trial)
    return dict(sorted(groups.items()))


def curve_on_grid(trials: list[TrialCurves], metric: str) -> tuple[np.ndarray, np.ndarray]:
    """``grid [G]`` of env steps up to the shortest trial and ``values [n_trials, G]`` interpolated.

    Steps before a trial's first finite value are NaN for that trial.
    """
    max_steps = min(np.nanmax(t.curves["env_steps"]) for t in trials)
    grid = np.linspace(0.0, max_steps, GRID_POINTS)
    rows = []
    for trial in trials:
        steps, values = trial.curves["env_steps"], trial.curves[metric]
        keep = np.isfinite(steps) & np.isfinite(values)
        if not keep.any():
            rows.append(np.full(GRID_POINTS, np.nan))
            continue
        row = np.interp(grid, steps[keep], values[keep])
        row[grid < steps[keep][0]] = np.nan
        rows.append(row)
    return grid, np.asarray(rows)


def plot_learning_curves(groups: dict[str, list[TrialCurves]], path: Path, title: str) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(CURVE_PANELS), figsize=(15, 4.2), dpi=90)
    for ax, (metric, ylabel) in zip(axes, CURVE_PANELS, strict=True):
        for index, (algorithm, trials) in enumerate(groups.items()):
            grid, values = curve_on_grid(trials, metric)
            if not np.isfinite(values).any():
                continue
            colour = f"C{index}"
            with warnings.catch_warnings():  # all-NaN grid columns before the first episode
                warnings.simplefilter("ignore", RuntimeWarning)
                mean = np.nanmean(values, axis=0)
                low, high = np.nanmin(values, axis=0), np.nanmax(values, axis=0)
            ax.plot(grid, mean, color=colour, label=f"{algorithm} (mean of {len(trials)} seeds)")
            ax.fill_between(grid, low, high, color=colour, alpha=0.2, linewidth=0)
        if metric == "success_rate":
            low, high = PUBLISHED["meyer_ppo"]["success_rate_range"]
            ax.axhspan(
                low,
                high,
                color="grey",
                alpha=0.15,
                label=PUBLISHED["meyer_ppo"]["label"] + " (84–100 %)",
            )
        if metric in ("success_rate", "collision_rate"):
            value = PUBLISHED["thesis_dreamerv2"][metric]
            ax.axhline(
                value,
                color="black",
                linestyle="--",
                linewidth=1.0,
                label=f"{PUBLISHED['thesis_dreamerv2']['label']} ({100 * value:.1f} %)",
            )
            ax.set_ylim(-0.02, 1.02)
        ax.set_xlabel("env steps")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    fig.suptitle(title + "  (band: min–max across seeds)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def summarise(groups: dict[str, list[TrialCurves]]) -> dict:
    """Per-algorithm final numbers with 95 % CIs across seeds, and per-trial rows."""
    algorithms = {}
    for algorithm, trials in groups.items():
        entry = {"n_trials": len(trials), "seeds": [t.seed for t in trials]}
        for metric in FINAL_METRICS + ("env_steps", "time_total_s"):
            values = [t.final(metric) for t in trials]
            mean, low, high = mean_ci95(values)
            if metric in RATE_METRICS:  # a rate's interval cannot leave [0, 1]
                low, high = (min(max(b, 0.0), 1.0) if math.isfinite(b) else b for b in (low, high))
            elif metric in (
                "env_steps",
                "time_total_s",
            ):  # nor can a count or a duration go below 0
                low = max(low, 0.0) if math.isfinite(low) else low
            n = sum(math.isfinite(v) for v in values)
            entry[metric] = {"mean": mean, "ci95_low": low, "ci95_high": high, "n": n}
        evaluations = [e for e in map(_evaluation_of, trials) if e is not None]
        entry["shown"] = "evaluation" if evaluations else "training"
        entry["evaluation"] = _evaluation_entry(evaluations) if evaluations else None
        algorithms[algorithm] = entry
    trial_rows = []
    for ts in groups.values():
        for t in ts:
            evaluation = _evaluation_of(t)
            trial_rows.append(
                {
                    "trial": t.name,
                    "algorithm": t.algorithm,
                    "seed": t.seed,
                    "iterations": t.n_iterations,
                    **{m: t.final(m) for m in FINAL_METRICS + ("env_steps", "time_total_s")},
                    "shown": "evaluation" if evaluation else "training",
                    "evaluation": _evaluation_entry([evaluation]) if evaluation else None,
                }
            )
    return {"algorithms": algorithms, "trials": trial_rows, "published": PUBLISHED}


def _evaluation_of(trial: TrialCurves) -> TrialEvaluation | None:
    return trial_evaluation(trial.path)


def _stat(estimate: Estimate) -> dict:
    return {
        "mean": estimate.value,
        "ci95_low": estimate.ci_low,
        "ci95_high": estimate.ci_high,
        "n": estimate.n,
    }


def _evaluation_entry(evaluations: list[TrialEvaluation]) -> dict:
    """Pooled evaluation numbers of ``evaluations`` (one per trial), JSON-ready."""
    pooled = pooled_evaluation(evaluations)
    return {
        "n_trials": len(evaluations),
        "episodes": sum(e.episodes for e in evaluations),
        "first_seed": min(e.first_seed for e in evaluations),
        **{metric: _stat(estimate) for metric, estimate in pooled.items()},
    }


def _pct(stat: dict) -> str:
    return _num({k: v if k in ("n", "of") else 100 * v for k, v in stat.items()}, 1, " %")


def _num(stat: dict, digits: int = 1, unit: str = "") -> str:
    """``mean [low, high]``; ``(n=k)`` when only k seeds reported the metric."""
    if not math.isfinite(stat["mean"]):
        return "–"
    text = f"{stat['mean']:.{digits}f}{unit}"
    if math.isfinite(stat["ci95_low"]):
        text += f" [{stat['ci95_low']:.{digits}f}, {stat['ci95_high']:.{digits}f}]"
    return text + (f" (n={stat['n']})" if stat["n"] < stat.get("of", stat["n"]) else "")


def markdown_report(summary: dict, results_dir: Path) -> str:
    lines = [
        f"# Algorithm comparison: `{results_dir}`",
        "",
        "The column *numbers* says what success, collision and return are. "
        "*evaluation on held-out seeds*: the sweep's seeded evaluation of each trial's best "
        "checkpoint on the task as defined, pooled over all episodes of the algorithm's trials; "
        "brackets are 95 % Wilson intervals over episodes (rates) and a Student-t interval over "
        "episodes (return). *training means*: each trial's last reported training metrics "
        "(running means over the env runners' latest episodes); brackets are 95 % Student-t "
        "intervals across seeds (rates clipped to [0, 100] %); (n=k): only k seeds had finished "
        "an episode. Env steps and wall time are always the training run's.",
        "",
        "| algorithm | seeds | numbers | success rate | collision rate | episode return "
        "| env steps | wall time [s] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for algorithm, entry in summary["algorithms"].items():
        entry = {
            k: ({**v, "of": entry["n_trials"]} if isinstance(v, dict) and "mean" in v else v)
            for k, v in entry.items()
        }
        shown = entry.get("evaluation") or entry
        lines.append(
            f"| {algorithm} | {entry['n_trials']} | {_shown_label(entry)} | "
            f"{_pct(shown['success_rate'])} | {_pct(shown['collision_rate'])} | "
            f"{_num(shown['episode_return'])} | "
            f"{_num(entry['env_steps'], 0)} | {_num(entry['time_total_s'], 0)} |"
        )
    thesis = PUBLISHED["thesis_dreamerv2"]
    lines.append(
        f"| *published: Brudeli 2023 DreamerV2* | 1 | *500 evaluation episodes* | "
        f"*{100 * thesis['success_rate']:.1f} %* | "
        f"*{100 * thesis['collision_rate']:.1f} %* | – | *1.3 M* | – |"
    )
    lines.append(
        "| *published: Meyer et al. PPO (static obstacles)* | – | – | *84–100 %* | – | – | – | – |"
    )
    lines += [
        "",
        "Published rows are the papers' numbers (thesis: 500 evaluation episodes of one run), "
        "not this sweep's.",
        "",
        "## Trials",
        "",
        "| trial | algorithm | seed | iterations | env steps | wall time [s] | numbers | success "
        "| collisions | return |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for row in summary["trials"]:
        evaluation = row.get("evaluation")
        if evaluation:
            success, collision = (
                _pct(evaluation["success_rate"]),
                _pct(evaluation["collision_rate"]),
            )
            episode_return = _num(evaluation["episode_return"])
        else:
            success, collision = _fraction(row["success_rate"]), _fraction(row["collision_rate"])
            episode_return = _number(row["episode_return"])
        lines.append(
            f"| {row['trial'][:60]} | {row['algorithm']} | {row['seed']} | {row['iterations']} | "
            f"{row['env_steps']:.0f} | {row['time_total_s']:.0f} | {_shown_label(row)} | "
            f"{success} | {collision} | {episode_return} |"
        )
    lines += ["", "![learning curves](learning_curves.png)", ""]
    return "\n".join(lines)


def _shown_label(entry: dict) -> str:
    """Which numbers a row shows, with the episode count of an evaluation."""
    evaluation = entry.get("evaluation")
    if not evaluation:
        return SHOWN["training"]
    return f"{SHOWN['evaluation']} ({evaluation['episodes']} episodes)"


def _number(value: float) -> str:
    return "–" if not math.isfinite(value) else f"{value:.1f}"


def _fraction(value: float) -> str:
    return "–" if not math.isfinite(value) else f"{100 * value:.1f} %"


def run(results_dir: str | Path, out_dir: str | Path | None = None) -> dict:
    """The whole tool as a function; returns the JSON summary it writes."""
    results_dir = Path(results_dir)
    trials = load_sweep(results_dir)
    groups = group_by_algorithm(trials)
    out = Path(out_dir) if out_dir is not None else results_dir / "comparison"
    out.mkdir(parents=True, exist_ok=True)
    plot_learning_curves(
        groups, out / "learning_curves.png", f"Learning curves: {results_dir.name}"
    )
    summary = summarise(groups)
    (out / "comparison.md").write_text(markdown_report(summary, results_dir))
    (out / "comparison.json").write_text(json.dumps(summary, indent=2, default=str))
    return summary


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m auv_ray.compare",
        description="Compare algorithms over a finished Tune sweep.",
    )
    parser.add_argument("results_dir", help="the sweep's results folder, e.g. results/seeds")
    parser.add_argument(
        "--out", default=None, help="output folder (default: RESULTS_DIR/comparison)"
    )
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        summary = run(args.results_dir, args.out)
    except (FileNotFoundError, ValueError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    out = Path(args.out) if args.out else Path(args.results_dir) / "comparison"
    for algorithm, entry in summary["algorithms"].items():
        shown = entry.get("evaluation") or entry
        print(
            f"{algorithm}: {entry['n_trials']} trials, success {_pct(shown['success_rate'])} "
            f"({_shown_label(entry)})"
        )
    print(f"report: {out / 'comparison.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
