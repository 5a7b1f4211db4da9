"""Evaluation reports: ``metrics.json`` (each metric with its 95 % CI), ``episodes.csv`` (one row
per episode) and ``summary.md`` (a table plus the trajectory pictures)."""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from auv_ray.envs.episode_metrics import NEAR_CORNER_M
from auv_ray.evaluation.formatting import shown
from auv_ray.evaluation.rollout import EpisodeRecord
from auv_ray.evaluation.stats import Estimate, mean_estimate, rate_estimate

# Metric name -> (label, how to estimate it from the outcomes).
METRICS = {
    "success_rate": ("success rate", lambda o: rate_estimate([x.success for x in o])),
    "collision_rate": ("collision rate", lambda o: rate_estimate([x.collision for x in o])),
    "progress_mean": ("mean progress", lambda o: mean_estimate([x.progress for x in o])),
    "cross_track_error_m_mean": (
        "mean abs. cross-track error [m]",
        lambda o: mean_estimate([x.mean_cross_track_error_m for x in o]),
    ),
    "cross_track_error_near_corners_m_mean": (
        f"mean abs. cross-track error within {NEAR_CORNER_M:g} m of a corner [m]",
        # episodes that never came near a corner (NaN) are left out
        lambda o: mean_estimate([x.mean_cross_track_error_near_corners_m for x in o]),
    ),
    "episode_length_mean": ("mean length [steps]", lambda o: mean_estimate([x.length for x in o])),
    "episode_return_mean": ("mean return", lambda o: mean_estimate([x.episode_return for x in o])),
}
CSV_COLUMNS = (
    "index",
    "seed",
    "success",
    "collision",
    "progress",
    "mean_cross_track_error_m",
    "mean_cross_track_error_near_corners_m",
    "length",
    "episode_return",
    "terminated",
    "truncated",
)


def compute_metrics(records: Sequence[EpisodeRecord]) -> dict[str, Estimate]:
    outcomes = [r.outcome for r in records]
    return {name: estimate(outcomes) for name, (_, estimate) in METRICS.items()}


def _json_number(value: float) -> float | None:
    return value if math.isfinite(value) else None


def write_metrics_json(path: Path, metrics: dict[str, Estimate], header: dict[str, Any]) -> None:
    body = {
        **header,
        "confidence": 0.95,
        "ci_methods": {
            "wilson": "Wilson score interval for a proportion",
            "student-t": "mean +- t(0.975, n-1) * sd / sqrt(n)",
        },
        "metrics": {
            name: {
                "value": _json_number(e.value),
                "ci95": [_json_number(e.ci_low), _json_number(e.ci_high)],
                "n": e.n,
                "method": e.method,
            }
            for name, e in metrics.items()
        },
    }
    path.write_text(json.dumps(body, indent=2, sort_keys=True) + "\n")


def write_episodes_csv(path: Path, records: Sequence[EpisodeRecord]) -> None:
    with path.open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(CSV_COLUMNS)
        for r in records:
            o = r.outcome
            writer.writerow(
                [
                    r.index,
                    r.seed,
                    int(o.success),
                    int(o.collision),
                    f"{o.progress:.6f}",
                    f"{o.mean_cross_track_error_m:.6f}",
                    f"{o.mean_cross_track_error_near_corners_m:.6f}",
                    o.length,
                    f"{o.episode_return:.6f}",
                    int(r.terminal_info.get("terminated", False)),
                    int(r.terminal_info.get("truncated", False)),
                ]
            )


def _fmt(value: float, rate: bool) -> str:
    return shown(value, percent=True) if rate else shown(value, significant=3)


def _limits_lines(header: dict[str, Any]) -> list[str]:
    """What ends an episode here, and the training-only limits that were removed."""
    lines = []
    limits = header.get("episode_limits")
    if limits:
        lines.append(
            f"Episode limits of the task as defined: {limits['max_episode_steps']} steps, "
            f"return floor {limits['min_cumulative_reward']:g}."
        )
    removed = header.get("removed_training_episode_limits")
    if removed:
        listed = ", ".join(f"{key} {value:g}" for key, value in sorted(removed.items()))
        lines.append(f"Removed the checkpoint's training-only episode limits ({listed}).")
    return ["", *lines] if lines else []


def write_summary_md(
    path: Path, metrics: dict[str, Estimate], header: dict[str, Any], pictures: Sequence[Path]
) -> None:
    lines = [
        f"# Evaluation of {header['algorithm']} on {header['env']}",
        "",
        f"Checkpoint: `{header['checkpoint']}`  ",
        f"{header['episodes']} episodes, seeds {header['seed']} .. "
        f"{header['seed'] + header['episodes'] - 1}, deterministic actions.",
        *_limits_lines(header),
        "",
        "| metric | value | 95 % CI | method |",
        "|---|---|---|---|",
    ]
    for name, e in metrics.items():
        rate = e.method == "wilson"
        lines.append(
            f"| {METRICS[name][0]} | {_fmt(e.value, rate)} | "
            f"[{_fmt(e.ci_low, rate)}, {_fmt(e.ci_high, rate)}] | {e.method} |"
        )
    lines += [
        "",
        "Rates: Wilson score interval. Means: Student's t interval.",
        "Success = goal reached without collision.",
    ]
    if pictures:
        lines += ["", "## Trajectories", ""]
        lines += [f"![{p.stem}]({p.relative_to(path.parent).as_posix()})" for p in pictures]
    path.write_text("\n".join(lines) + "\n")
