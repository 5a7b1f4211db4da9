"""Read what a recording needs from a live ``AUVEnv``: its config and the reward's inputs.

The env computes its reward from the current scene's velocity, the navigation's look-ahead unit
vector and the rangefinder reading (``AUVEnv.step``); the probe reads the same objects right after
a step, so a recording holds exactly what ``los_colav_reward`` saw.
"""

from __future__ import annotations

from typing import Any

import numpy as np

# Public read-only views of AUVEnv; ``scene``, ``navigation`` and ``rangefinder_reading`` are
# refreshed by every reset and step.
_NEEDED = ("config", "reward_params", "rangefinder", "scene", "navigation", "rangefinder_reading")


class EnvProbe:
    """Wraps one env (a ``gym.make`` result or an ``AUVEnv``)."""

    def __init__(self, env):
        self._env = env.unwrapped
        self._env_id = env.spec.id if env.spec is not None else type(self._env).__name__
        missing = [name for name in _NEEDED if not hasattr(self._env, name)]
        if missing:
            raise TypeError(
                f"{type(self._env).__name__} is not an auv_ray AUVEnv (lacks {', '.join(missing)})"
            )

    def episode_header(self, seed: int | None) -> dict[str, Any]:
        """Constructor arguments of an ``EpisodeRecorder`` for the episode just reset."""
        env = self._env
        return {
            "env_id": self._env_id,
            "seed": seed,
            "env_config": env.config,
            "reward_params": dict(env.reward_params),
            "ray_angles_body_rad": env.rangefinder.ray_angles_body_rad,
            "path_points_m": env.scene.path_points_m,
        }

    def reward_inputs(self) -> tuple[np.ndarray, np.ndarray, Any]:
        """(velocity NED [m/s], look-ahead unit vector NED, rangefinder reading) last step."""
        env = self._env
        return (
            np.array(env.scene.velocity_ned_mps, dtype=np.float64),
            np.array(env.navigation.lookahead_unit_ned, dtype=np.float64),
            env.rangefinder_reading,
        )
