"""Automatic classification of recorded trajectories into the classes of thesis Table 3.3.

The rule looks only at what the vessel did (its states and the episode outcome), never at the
reward, so that a reward function can be judged against it. It is applied in this order, the
first match wins:

1. ``success``   — the episode reached the goal and did not collide.
2. ``still``     — mean speed through the water ``sqrt(u^2 + v^2)`` below
   ``still_max_mean_speed_mps`` (the vessel barely moves).
3. ``backwards`` — the vessel ended at least ``backwards_min_goal_gain_m`` farther from the goal
   than it started (it moved away from the goal).
4. ``progress``  — the path progress grew by at least ``progress_min_gain`` (a fraction of the path
   length) but the goal was not reached (collision or truncation).
5. ``circle``    — the heading turned at least ``circle_min_turns`` full turns in one direction
   (net, from the unwrapped heading) without getting anywhere.
6. ``other``     — none of the above (e.g. a short aimless episode); excluded from eq. 3.16.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

TRAJECTORY_CLASSES = ("backwards", "circle", "still", "progress", "success")
OTHER_CLASS = "other"


@dataclass(frozen=True)
class ClassificationRule:
    """Thresholds of the classification rule (module docstring)."""

    still_max_mean_speed_mps: float = 0.2  # [m/s]
    backwards_min_goal_gain_m: float = 50.0  # [m]
    progress_min_gain: float = 0.05  # fraction of the path length
    circle_min_turns: float = 2.0  # full turns

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


@dataclass(frozen=True)
class TrajectoryFeatures:
    """The quantities the rule looks at, kept so a report can show why a class was chosen."""

    mean_speed_mps: float
    goal_distance_gain_m: float  # final minus initial distance to the goal [m]
    progress_gain: float  # final minus initial path progress
    net_turns: float  # |unwrapped heading change| / 2 pi
    reached_goal: bool
    collision: bool


def trajectory_features(
    states_Tp1x6: np.ndarray,
    progress_Tp1: np.ndarray,
    goal_distance_m_Tp1: np.ndarray,
    reached_goal: bool,
    collision: bool,
) -> TrajectoryFeatures:
    """Summarise one trajectory. ``states`` rows are [x, y, psi, u, v, r] from reset to the end."""
    states = np.asarray(states_Tp1x6, dtype=np.float64)
    if states.ndim != 2 or states.shape[1] != 6 or len(states) < 2:
        raise ValueError(f"states must have shape [T+1 >= 2, 6], got {states.shape}")
    speed_mps = np.hypot(states[1:, 3], states[1:, 4])
    heading_unwrapped_rad = np.unwrap(states[:, 2])
    return TrajectoryFeatures(
        mean_speed_mps=float(speed_mps.mean()),
        goal_distance_gain_m=float(goal_distance_m_Tp1[-1] - goal_distance_m_Tp1[0]),
        progress_gain=float(progress_Tp1[-1] - progress_Tp1[0]),
        net_turns=float(abs(heading_unwrapped_rad[-1] - heading_unwrapped_rad[0]) / (2 * np.pi)),
        reached_goal=bool(reached_goal),
        collision=bool(collision),
    )


def classify(features: TrajectoryFeatures, rule: ClassificationRule = ClassificationRule()) -> str:
    """The class of Table 3.3 (or ``other``) by the ordered rule of the module docstring."""
    if features.reached_goal and not features.collision:
        return "success"
    if features.mean_speed_mps < rule.still_max_mean_speed_mps:
        return "still"
    if features.goal_distance_gain_m >= rule.backwards_min_goal_gain_m:
        return "backwards"
    if features.progress_gain >= rule.progress_min_gain:
        return "progress"
    if features.net_turns >= rule.circle_min_turns:
        return "circle"
    return OTHER_CLASS
