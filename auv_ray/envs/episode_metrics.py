"""Per-episode task metrics, computed the same way in training (callbacks) and in evaluation.

An :class:`EpisodeTally` is fed the env's ``info`` dict after every step and the reward; at the
end it yields an :class:`EpisodeOutcome`. Success means the goal was reached without a collision.
The env's info keys are ``collision``, ``reached_goal``, ``progress`` (path fraction in [0, 1]),
``cross_track_error`` [m] and ``corner_distance`` [m] (arclength from the nearest path point to the
nearest path corner, ``auv_ray.envs.path.Path.corner_arclengths``): the cross-track error within
``NEAR_CORNER_M`` of a corner is averaged apart, since that is where a look-ahead point along the
path makes the vessel cut across (thesis §6.2).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

NEAR_CORNER_M = 100.0  # steps whose nearest path point is this close to a corner [m]


@dataclass(frozen=True)
class EpisodeOutcome:
    """What one finished episode achieved."""

    success: bool  # reached the goal without colliding
    collision: bool
    progress: float  # path fraction reached at the end, in [0, 1]
    mean_cross_track_error_m: float  # mean of |cross-track error| over the steps [m]
    length: int  # steps
    episode_return: float  # sum of raw rewards
    # mean of |cross-track error| over the steps within NEAR_CORNER_M of a corner [m]; NaN: none
    mean_cross_track_error_near_corners_m: float = math.nan


class EpisodeTally:
    """Accumulates one episode step by step (constant memory)."""

    def __init__(self) -> None:
        self.steps = 0
        self.abs_cte_sum_m = 0.0
        self.corner_steps = 0
        self.abs_cte_corner_sum_m = 0.0
        self.reward_sum = 0.0
        self.last_info: Mapping[str, Any] = {}

    def add_step(self, info: Mapping[str, Any], reward: float = 0.0) -> None:
        self.steps += 1
        abs_cte_m = abs(float(info.get("cross_track_error", 0.0)))
        self.abs_cte_sum_m += abs_cte_m
        if float(info.get("corner_distance", math.inf)) <= NEAR_CORNER_M:
            self.corner_steps += 1
            self.abs_cte_corner_sum_m += abs_cte_m
        self.reward_sum += float(reward)
        self.last_info = info

    def to_state(self) -> dict[str, Any]:
        """Plain-dict form, for storage in an RLlib episode's ``custom_data``."""
        return {
            "steps": self.steps,
            "abs_cte_sum_m": self.abs_cte_sum_m,
            "corner_steps": self.corner_steps,
            "abs_cte_corner_sum_m": self.abs_cte_corner_sum_m,
            "reward_sum": self.reward_sum,
        }

    @classmethod
    def from_state(cls, state: Mapping[str, Any]) -> EpisodeTally:
        tally = cls()
        tally.steps = int(state["steps"])
        tally.abs_cte_sum_m = float(state["abs_cte_sum_m"])
        tally.corner_steps = int(state.get("corner_steps", 0))
        tally.abs_cte_corner_sum_m = float(state.get("abs_cte_corner_sum_m", 0.0))
        tally.reward_sum = float(state["reward_sum"])
        return tally

    def outcome(
        self, final_info: Mapping[str, Any] | None = None, episode_return: float | None = None
    ) -> EpisodeOutcome:
        """The finished episode; ``final_info`` defaults to the last info added."""
        info = self.last_info if final_info is None else final_info
        collision = bool(info.get("collision", False))
        reached_goal = bool(info.get("reached_goal", False))
        return EpisodeOutcome(
            success=reached_goal and not collision,
            collision=collision,
            progress=float(info.get("progress", 0.0)),
            mean_cross_track_error_m=self.abs_cte_sum_m / self.steps if self.steps else math.nan,
            length=self.steps,
            episode_return=self.reward_sum if episode_return is None else float(episode_return),
            mean_cross_track_error_near_corners_m=(
                self.abs_cte_corner_sum_m / self.corner_steps if self.corner_steps else math.nan
            ),
        )
