"""The comparison picture: held-out success on a log env-step axis and the training means.

``plot_learning_curves`` draws, for the trials of a sweep grouped by algorithm, the success of
each trial's best checkpoint on held-out episodes (Wilson intervals; one marker per trial, one
per algorithm pooled) beside the published numbers, and the training means of path progress and
episode return (mean across seeds on a common env-step grid, shaded min–max). Training success is
not drawn: training episodes cut short can never succeed.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from auv_ray.evaluation.stats import Estimate
from auv_ray.evaluation.sweep_reports import pooled_evaluation, trial_evaluation
from auv_ray.interpret.comparison import PUBLISHED
from auv_ray.interpret.tune_results import TrialCurves

CURVE_PANELS = (
    ("progress", "training mean: path progress"),
    ("episode_return", "training mean: episode return (raw)"),
)
GRID_POINTS = 100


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
        evaluated = [(t, e) for t in trials if (e := trial_evaluation(t.path)) is not None]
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
