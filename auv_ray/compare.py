"""Compare algorithms over a finished sweep: ``python -m auv_ray.compare RESULTS_DIR [--out DIR]``.

Reads every Tune trial under ``RESULTS_DIR`` (``progress.csv``/``params.json``, see
``auv_ray.interpret.tune_results``) and writes under ``--out``:

- ``learning_curves.png``, on a log env-step axis: the success of each trial's best checkpoint
  on the held-out episodes the sweep evaluates after training (Wilson intervals; one marker per
  trial at its env steps, one per algorithm pooled), with the published numbers as labelled
  references: Brudeli 2023 (DreamerV2, 76.8 % success after 1.3 M steps, 500 evaluation
  episodes) and Meyer et al. (PPO, 84–100 % success, static obstacles only), the papers' numbers,
  not this sweep's. Beside it the *training means* of path progress and episode return, one line
  per algorithm (mean across seeds on a common env-step grid, shaded min–max across seeds);
  training success is not drawn, since training episodes cut short can never succeed.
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
    ("progress", "training mean: path progress"),
    ("episode_return", "training mean: episode return (raw)"),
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


def steps_label(value: float, _position: object = None) -> str:
    """An env-step tick: 500, 20 k, 1.3 M."""
    for scale, unit in ((1e6, " M"), (1e3, " k")):
        if abs(value) >= scale:
            return f"{value / scale:g}{unit}"
    return f"{value:g}"


def _log_steps_axis(ax) -> None:
    from matplotlib.ticker import FuncFormatter, NullFormatter

    ax.set_xscale("log")
    ax.xaxis.set_major_formatter(FuncFormatter(steps_label))
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel("env steps (log scale)")
    ax.grid(alpha=0.3, which="both")


def _error_bar(ax, steps: float, estimate: Estimate, **style) -> None:
    below, above = estimate.value - estimate.ci_low, estimate.ci_high - estimate.value
    ax.errorbar([steps], [estimate.value], yerr=[[below], [above]], linestyle="none", **style)


def _plot_evaluations(ax, groups: dict[str, list[TrialCurves]]) -> None:
    """Held-out success per trial and pooled per algorithm, with Wilson intervals."""
    shown = False
    for index, (algorithm, trials) in enumerate(groups.items()):
        evaluated = [(t, e) for t in trials if (e := _evaluation_of(t)) is not None]
        if not evaluated:
            continue
        shown = True
        for trial, evaluation in evaluated:
            estimate = pooled_evaluation([evaluation])["success_rate"]
            _error_bar(
                ax,
                trial.final("env_steps"),
                estimate,
                color=f"C{index}",
                marker="o",
                markersize=4,
                alpha=0.45,
                capsize=2,
            )
        pooled = pooled_evaluation([e for _, e in evaluated])["success_rate"]
        steps = float(np.mean([t.final("env_steps") for t, _ in evaluated]))
        _error_bar(
            ax,
            steps,
            pooled,
            color=f"C{index}",
            marker="D",
            markersize=8,
            capsize=4,
            label=f"{algorithm}: {100 * pooled.value:.0f} % of {pooled.n} episodes "
            f"({len(evaluated)} trials)",
        )
    low, high = PUBLISHED["meyer_ppo"]["success_rate_range"]
    ax.axhspan(
        low, high, color="grey", alpha=0.15, label=PUBLISHED["meyer_ppo"]["label"] + " (84–100 %)"
    )
    thesis = PUBLISHED["thesis_dreamerv2"]
    ax.plot(
        [thesis["env_steps"]],
        [thesis["success_rate"]],
        marker="*",
        markersize=11,
        color="black",
        linestyle="none",
        label=f"{thesis['label']} ({100 * thesis['success_rate']:.1f} %)",
    )
    if not shown:
        ax.text(
            0.5,
            0.5,
            "no held-out evaluation in this sweep\n(evaluation_episodes: 0)",
            transform=ax.transAxes,
            ha="center",
            va="center",
            fontsize=9,
        )
    ax.set_ylim(-0.02, 1.02)
    ax.set_ylabel("success on held-out episodes")
    ax.set_title("each trial's best checkpoint, evaluated after training", fontsize=9)


def plot_learning_curves(groups: dict[str, list[TrialCurves]], path: Path, title: str) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 1 + len(CURVE_PANELS), figsize=(15, 4.2), dpi=90)
    _plot_evaluations(axes[0], groups)
    for ax, (metric, ylabel) in zip(axes[1:], CURVE_PANELS, strict=True):
        for index, (algorithm, trials) in enumerate(groups.items()):
            grid, values = curve_on_grid(trials, metric)
            if not np.isfinite(values).any():
                continue
            colour = f"C{index}"
            with warnings.catch_warnings():  # all-NaN grid columns before the first episode
                warnings.simplefilter("ignore", RuntimeWarning)
                mean = np.nanmean(values, axis=0)
                low, high = np.nanmin(values, axis=0), np.nanmax(values, axis=0)
            shown = grid > 0  # the log axis starts at the first env step
            label = f"{algorithm} (mean of {len(trials)} seeds, band min–max)"
            ax.plot(grid[shown], mean[shown], color=colour, label=label)
            ax.fill_between(
                grid[shown], low[shown], high[shown], color=colour, alpha=0.2, linewidth=0
            )
        if metric == "progress":
            ax.set_ylim(-0.02, 1.02)
        ax.set_ylabel(ylabel)
        ax.set_title("training episodes (may be cut short by training-only limits)", fontsize=9)
    for ax in axes:
        _log_steps_axis(ax)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7, loc="best")
    fig.suptitle(title, fontsize=10)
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
        groups,
        out / "learning_curves.png",
        f"{results_dir.name}: held-out evaluation and training means",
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
