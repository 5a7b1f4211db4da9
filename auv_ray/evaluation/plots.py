"""Trajectory pictures of evaluation episodes (matplotlib, no display needed): the path, the
static and moving obstacles at the episode's end, the vessel's track, and the outcome."""

from __future__ import annotations

from pathlib import Path

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Circle, Polygon  # noqa: E402

from auv_ray.evaluation.rollout import EpisodeRecord  # noqa: E402


def outcome_label(record: EpisodeRecord) -> str:
    o = record.outcome
    if o.success:
        return "success"
    if o.collision:
        return "collision"
    return "timeout / low return" if record.terminal_info.get("truncated") else "ended"


VIEW_MARGIN_M = 150.0  # shown around the path and the track [m]; farther obstacles are cut off


def _frame_path_and_track(ax, record: EpisodeRecord) -> None:
    """Axis limits around the path and the track (moving vessels may be kilometres away)."""
    parts = []
    if record.scene is not None:
        parts.append(record.scene.path_points_m)
    if record.track_m is not None and len(record.track_m):
        parts.append(record.track_m)
    if not parts:
        ax.autoscale_view()
        return
    points = np.concatenate(parts)
    low, high = points.min(axis=0) - VIEW_MARGIN_M, points.max(axis=0) + VIEW_MARGIN_M
    ax.set_xlim(low[1], high[1])  # east
    ax.set_ylim(low[0], high[0])  # north


def plot_trajectory(record: EpisodeRecord, path: Path) -> Path:
    """Draw ``record`` (NED: north up, east right) and save it as a PNG at ``path``."""
    fig, ax = plt.subplots(figsize=(6, 6), dpi=100)
    scene = record.scene
    if scene is not None:
        ax.plot(
            scene.path_points_m[:, 1],
            scene.path_points_m[:, 0],
            "--",
            color="tab:blue",
            lw=1.2,
            label="path",
        )
        for (x, y), r in zip(scene.circle_centers_m, scene.circle_radii_m, strict=True):
            ax.add_patch(Circle((y, x), r, color="tab:gray", alpha=0.6))
        for hull in scene.vessel_hulls_m:
            ax.add_patch(Polygon(hull[:, ::-1], closed=True, color="tab:orange", alpha=0.8))
    if record.track_m is not None and len(record.track_m):
        track = record.track_m
        colour = "tab:green" if record.outcome.success else "tab:red"
        ax.plot(track[:, 1], track[:, 0], color=colour, lw=1.8, label="vessel track")
        ax.plot(track[0, 1], track[0, 0], "o", color="black", ms=5, label="start")
        ax.plot(track[-1, 1], track[-1, 0], "x", color=colour, ms=9, mew=2, label="end")
    o = record.outcome
    ax.set_title(
        f"episode {record.index} (seed {record.seed}): {outcome_label(record)}\n"
        f"progress {100 * o.progress:.0f} %, {o.length} steps, return {o.episode_return:.0f}",
        fontsize=9,
    )
    ax.set_xlabel("east [m]")
    ax.set_ylabel("north [m]")
    _frame_path_and_track(ax, record)
    ax.set_aspect("equal")
    ax.legend(loc="best", fontsize=7)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return path
