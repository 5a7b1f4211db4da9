"""Reward tuning on recorded trajectories: each recording's rewards recomputed under chosen
parameters, its trajectory class, the cumulative-reward picture (thesis Fig. 3.5 style) and the
report of the return ordering of thesis eq. 3.16 (``python -m auv_ray.reward_tuning``)."""

from __future__ import annotations

import logging
from collections import Counter
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from auv_ray.evaluation.formatting import shown
from auv_ray.interpret.recording import EpisodeRecording
from auv_ray.interpret.reward_ordering import PairCheck
from auv_ray.interpret.reward_replay import (
    first_truncation_step,
    recompute_rewards,
    resolve_reward_params,
)
from auv_ray.interpret.trajectory_classes import (
    OTHER_CLASS,
    TRAJECTORY_CLASSES,
    ClassificationRule,
    classify,
    trajectory_features,
)

logger = logging.getLogger(__name__)

SHIPPED_RECORDINGS_DIR = Path(__file__).parents[1] / "data" / "recordings"
CLASS_COLOURS = {
    "backwards": "tab:red",
    "circle": "tab:orange",
    "still": "tab:gray",
    "progress": "tab:blue",
    "success": "tab:green",
    OTHER_CLASS: "tab:purple",
}


@dataclass
class TrajectoryResult:
    """One recording under the evaluated parameters."""

    file: str
    label: str
    env_id: str
    trajectory_class: str
    n_steps: int
    recorded_return: float
    recomputed_return: float
    would_truncate_at_step: int | None  # the env's low-return truncation under these parameters
    features: dict
    cumulative_reward: np.ndarray  # [T] under the evaluated parameters


def find_recordings(paths: list[str]) -> list[Path]:
    """Expand files and folders into ``.npz`` files, with a clear error for a bad path."""
    if not paths:
        paths = [str(SHIPPED_RECORDINGS_DIR)]
    files: list[Path] = []
    for raw in paths:
        path = Path(raw)
        if path.is_dir():
            found = sorted(path.glob("*.npz"))
            if not found:
                raise FileNotFoundError(f"no .npz recordings in folder {path}")
            files.extend(found)
        elif path.is_file():
            files.append(path)
        else:
            raise FileNotFoundError(f"recording path does not exist: {path}")
    return files


def evaluate_recordings(
    recordings: list[tuple[Path, EpisodeRecording]],
    preset: str | None,
    overrides: dict[str, float],
    rule: ClassificationRule,
) -> tuple[list[TrajectoryResult], dict[str, float] | None]:
    """Recompute, classify and summarise every recording.

    Returns the per-trajectory results and the parameters used (None when each recording was
    evaluated under its own recorded parameters and those differ between recordings).
    """
    results: list[TrajectoryResult] = []
    used: list[dict[str, float]] = []
    for path, recording in recordings:
        params = resolve_reward_params(
            base=recording.reward_params, preset=preset, overrides=overrides
        )
        used.append(params)
        rewards_T, _, _ = recompute_rewards(recording, params)
        features = trajectory_features(
            recording.states,
            recording.progress,
            recording.goal_distance_m,
            reached_goal=bool(recording.reached_goal[-1]),
            collision=bool(recording.collision.any()),
        )
        min_return = float(recording.env_config.get("min_cumulative_reward", -np.inf))
        results.append(
            TrajectoryResult(
                file=path.name,
                label=recording.label,
                env_id=recording.env_id,
                trajectory_class=classify(features, rule),
                n_steps=recording.n_steps,
                recorded_return=recording.episode_return,
                recomputed_return=float(rewards_T.sum()),
                would_truncate_at_step=first_truncation_step(rewards_T, min_return),
                features=asdict(features),
                cumulative_reward=np.cumsum(rewards_T),
            )
        )
    common = used[0] if all(p == used[0] for p in used) else None
    return results, common


def returns_by_class(results: list[TrajectoryResult]) -> dict[str, list[float]]:
    grouped: dict[str, list[float]] = {name: [] for name in TRAJECTORY_CLASSES}
    for result in results:
        if result.trajectory_class in grouped:
            grouped[result.trajectory_class].append(result.recomputed_return)
    return grouped


def plot_cumulative_rewards(results: list[TrajectoryResult], title: str, path: Path) -> Path:
    """Cumulative reward against time step, one line per trajectory, coloured by class."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 4.5), dpi=100)
    labelled: set[str] = set()
    for result in results:
        name = result.trajectory_class
        ax.plot(
            np.arange(1, result.n_steps + 1),
            result.cumulative_reward,
            color=CLASS_COLOURS.get(name, "black"),
            label=None if name in labelled else name,
            linewidth=1.4,
        )
        labelled.add(name)
    ax.axhline(0.0, color="black", linewidth=0.6)
    ax.set_xlabel("time step [s]")
    ax.set_ylabel("cumulative reward")
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(title="class (Table 3.3)", fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def nothing_checked_reason(results: list[TrajectoryResult]) -> str:
    """Why no pair of eq. 3.16 could be compared: what the trajectories were classified as."""
    counts = Counter(r.trajectory_class for r in results)
    found = ", ".join(f"{n} of class {name}" for name, n in sorted(counts.items()))
    return f"no trajectory falls in a class that eq. 3.16 orders ({found or 'no trajectories'})"


def ordering_finding(checks: list[PairCheck], results: list[TrajectoryResult]) -> str:
    """The closing sentence of a run: violated pairs, nothing checked (and why), or holds."""
    violated = [c.label for c in checks if c.status == "violated"]
    if violated:
        return "eq. 3.16 VIOLATED: " + "; ".join(violated)
    num_checked = sum(1 for c in checks if c.status != "not checked")
    if not num_checked:
        return f"eq. 3.16 not checked: {nothing_checked_reason(results)}"
    return f"eq. 3.16 holds for the {num_checked} of {len(checks)} pairs checked"


def markdown_report(
    results: list[TrajectoryResult],
    checks: list[PairCheck],
    params: dict[str, float] | None,
    params_label: str,
    rule: ClassificationRule,
) -> str:
    violated = [c for c in checks if c.status == "violated"]
    unchecked = [c for c in checks if c.status == "not checked"]
    lines = ["# Reward tuning on recorded trajectories", ""]
    lines.append(f"Parameters: {params_label}.")
    if params is not None:
        lines.append("")
        lines.append(", ".join(f"`{k}={v:g}`" for k, v in sorted(params.items())))
    lines += [
        "",
        "## Eq. 3.16: R(backwards) < R(circle) ≈ R(still) < 0 < R(progress) < R(success)",
        "",
    ]
    if violated:
        lines.append("**Violated:** " + "; ".join(_check_text(c) for c in violated) + ".")
    elif len(unchecked) == len(checks):
        lines.append(f"Nothing could be checked: {nothing_checked_reason(results)}.")
    else:
        lines.append("**Holds** for every pair that could be checked.")
    if unchecked:
        lines.append("")
        lines.append(
            "Not checked (a class without trajectories): "
            + ", ".join(c.label for c in unchecked)
            + "."
        )
    lines += ["", "| relation | status | left | right |", "|---|---|---|---|"]
    for check in checks:
        lines.append(
            f"| {check.label} | {check.status} | "
            f"{_fmt(check.left_value)} | {_fmt(check.right_value)} |"
        )
    lines += [
        "",
        "## Classes",
        "",
        "| class | n | mean return | min | max |",
        "|---|---|---|---|---|",
    ]
    for name, values in returns_by_class(results).items():
        if values:
            lines.append(
                f"| {name} | {len(values)} | {np.mean(values):.1f} | "
                f"{min(values):.1f} | {max(values):.1f} |"
            )
        else:
            lines.append(f"| {name} | 0 | – | – | – |")
    lines += [
        "",
        "## Trajectories",
        "",
        "| file | driver | class | steps | recorded return | recomputed return "
        "| low-return truncation at |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in results:
        truncation = "–" if r.would_truncate_at_step is None else str(r.would_truncate_at_step)
        lines.append(
            f"| {r.file} | {r.label or '–'} | {r.trajectory_class} | {r.n_steps} | "
            f"{r.recorded_return:.1f} | {r.recomputed_return:.1f} | {truncation} |"
        )
    lines += [
        "",
        "Classification rule (first match wins): success = goal reached without collision; "
        f"still = mean speed < {rule.still_max_mean_speed_mps:g} m/s; backwards = ended ≥ "
        f"{rule.backwards_min_goal_gain_m:g} m farther from the goal; "
        f"progress = path progress grew by ≥ {rule.progress_min_gain:g}; "
        f"circle = heading turned ≥ {rule.circle_min_turns:g} net turns; else other. "
        "A strict pair A < B holds when max R(A) < min R(B); circle ≈ still compares class means.",
        "",
        "![cumulative rewards](cumulative_rewards.png)",
        "",
    ]
    return "\n".join(lines)


def _check_text(check: PairCheck) -> str:
    return f"{check.label} ({_fmt(check.left_value)} vs {_fmt(check.right_value)})"


def _fmt(value: float | None) -> str:
    return shown(value)
