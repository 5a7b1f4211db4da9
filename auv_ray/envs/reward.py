"""The thesis's path-following + collision-avoidance reward (Brudeli 2023, eqs. 3.8-3.13).

Per step, with every parameter taken from ``params`` (a dict with exactly the keys of
``REWARD_PARAM_RANGES``)::

    path     = s * lambda_ * r~_path
    colav    = s * (1 - lambda_) * r_colav
    existence = s * existence_reward
    goal     = s * goal_reward * [reached_goal]
    collision = s * collision_reward * [collision]   (and then path = colav = existence = goal = 0)

    r_path  = path_reward_scale * (v_ned . g_LA) / path_speed_normalisation_mps     (eq. 3.11)
    r~_path = negative_multiplier * r_path if r_path < 0 else r_path               (eq. 3.12)
    r_colav = -colav_reward_scale * colav_amplitude
              * sum_i w_i exp(gamma_v_y * max(0, v_y_i) - gamma_x * d_i) / sum_i w_i  (eq. 3.8)
    w_i     = 1 / (1 + gamma_theta * |theta_i|)

with ``s = reward_scale``, ``v_ned . g_LA = U cos(chi~)`` (the over-ground velocity projected on the
unit vector to the look-ahead point), ``d_i`` the ray distance [m], ``v_y_i`` the radial speed of
the obstacle hit by ray i toward the vessel [m/s] and ``theta_i`` the body ray angle [rad].
The reward is the sum of the terms.

Where the thesis text and gym-auv's code (fe7dbb9) differ, and what we do:

- ``zeta(theta_i)`` in eq. 3.8 is not defined in the thesis and not in the code: we use 1.
- Eq. 3.8 says ``x_i`` is a closeness in (0, 1) and the term is positive; with a closeness,
  ``exp(-gamma_x x_i)`` would *reward* nearby obstacles. The code uses the distance in metres, a
  minus sign and a factor R = 150: we do the same (``colav_amplitude`` = 150) in both presets.
- ``v_y`` is measured and used here; in gym-auv it never reached the reward (always 0).
- ``r_exists`` = +0.55 is added in eq. 3.13 but subtracted in the code; only the subtraction
  satisfies R(still) < 0 of eq. 3.16, so ``existence_reward`` = -0.55 in both presets.
- The code adds ``+10`` on the goal step and multiplies everything by ``reward_scale`` (0.6);
  neither is in the thesis. Preset ``gym-auv-fe7dbb9`` keeps them, preset ``thesis`` uses 0 and 1.
- Eq. 3.11 divides by ``U_max``, whose value the thesis does not give; the code (whose parameters
  Table 3.5 matches, commit 7112d32) divides by nothing. Both presets use 1 m/s.
- The code's collision reward is ``-500 * (1 - lambda_) * reward_scale`` = -150. Here the collision
  reward is ``reward_scale * collision_reward`` with no lambda weighting, as eq. 3.13 writes it, so
  preset ``gym-auv-fe7dbb9`` stores ``collision_reward`` = -250 (= -500 * (1 - 0.5)).
- The thesis's ``tanh`` squashing (eq. 3.14) is not applied here; it is an algorithm option.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from auv_ray.config_rules import Range
from auv_ray.envs.rangefinder import RangefinderReading

REWARD_PARAM_RANGES: dict[str, Range] = {
    "gamma_theta": Range(low=0.0, high=1e3),  # angular weighting of the colav term [1/rad]
    "gamma_x": Range(low=0.0, high=10.0),  # distance decay of the colav term [1/m]
    "gamma_v_y": Range(low=0.0, high=10.0),  # radial-speed growth of the colav term [s/m]
    "lambda_": Range(low=0.0, high=1.0),  # path vs colav trade-off
    "path_reward_scale": Range(low=0.0, high=100.0),  # beta_path
    "path_speed_normalisation_mps": Range(low=1e-3, high=100.0),  # U_max of eq. 3.11 [m/s]
    "negative_multiplier": Range(low=1.0, high=100.0),  # beta_path^- of eq. 3.12
    "colav_reward_scale": Range(low=0.0, high=100.0),  # beta_colav
    "colav_amplitude": Range(low=0.0, high=1e4),  # gym-auv's factor R on the colav term
    # Added every step (negative: a living penalty).
    "existence_reward": Range(low=-100.0, high=100.0),
    "goal_reward": Range(low=0.0, high=1e4),  # added on the step that reaches the goal
    # The whole (pre-scale) reward of a collision step.
    "collision_reward": Range(low=-1e5, high=0.0),
    "reward_scale": Range(low=1e-6, high=100.0),  # global multiplier
}

REWARD_PRESETS: dict[str, dict[str, float]] = {
    # Thesis Table 3.5 with the thesis text where the table is silent (no goal bonus, no scale).
    "thesis": {
        "gamma_theta": 10.0,
        "gamma_x": 0.1,
        "gamma_v_y": 1.0,
        "lambda_": 0.5,
        "path_reward_scale": 1.5,
        "path_speed_normalisation_mps": 1.0,
        "negative_multiplier": 2.0,
        "colav_reward_scale": 0.2,
        "colav_amplitude": 150.0,
        "existence_reward": -0.55,
        "goal_reward": 0.0,
        "collision_reward": -500.0,
        "reward_scale": 1.0,
    },
    # gym-auv commit fe7dbb9 (LosColavParams), the code that produced the published run.
    "gym-auv-fe7dbb9": {
        "gamma_theta": 10.0,
        "gamma_x": 0.1,
        "gamma_v_y": 1.0,
        "lambda_": 0.5,
        "path_reward_scale": 2.5,
        "path_speed_normalisation_mps": 1.0,
        "negative_multiplier": 2.0,
        "colav_reward_scale": 0.2,
        "colav_amplitude": 150.0,
        "existence_reward": -0.55,  # lambda_ * (2 * neutral_speed + 1), subtracted
        "goal_reward": 10.0,
        "collision_reward": -250.0,  # -500 * (1 - lambda_)
        "reward_scale": 0.6,
    },
}

DEFAULT_REWARD_PRESET = "gym-auv-fe7dbb9"

REWARD_TERMS = ("path", "colav", "existence", "goal", "collision")


def reward_params(preset: str = DEFAULT_REWARD_PRESET, **overrides: float) -> dict[str, float]:
    """A full parameter dict: the named preset with ``overrides`` applied, validated."""
    if preset not in REWARD_PRESETS:
        raise KeyError(
            f"reward preset {preset!r} is unknown; choose one of {sorted(REWARD_PRESETS)}"
        )
    params = dict(REWARD_PRESETS[preset])
    params.update(overrides)
    validate_reward_params(params)
    return params


def validate_reward_params(params: dict[str, Any]) -> None:
    """Raise ``KeyError``/``ValueError`` naming the first missing, unknown or out-of-range key."""
    for key in params:
        if key not in REWARD_PARAM_RANGES:
            raise KeyError(
                f"reward.{key} is not a reward parameter; allowed: {sorted(REWARD_PARAM_RANGES)}"
            )
    for key, rule in REWARD_PARAM_RANGES.items():
        if key not in params:
            raise KeyError(f"reward.{key} is missing")
        problem = rule.problem(params[key])
        if problem:
            raise ValueError(f"reward.{key} {problem}, got {params[key]!r}")


def angular_weights(ray_angles_body_rad: np.ndarray, gamma_theta: float) -> np.ndarray:
    """[n_rays] w_i = 1 / (1 + gamma_theta |theta_i|): 1 dead ahead, small astern."""
    return 1.0 / (1.0 + gamma_theta * np.abs(np.asarray(ray_angles_body_rad, dtype=float)))


def path_reward(
    params: dict[str, float], velocity_ned_mps: np.ndarray, lookahead_unit_ned: np.ndarray
) -> float:
    """r~_path of eqs. 3.11-3.12 (before lambda_ and reward_scale)."""
    along_mps = float(
        velocity_ned_mps[0] * lookahead_unit_ned[0] + velocity_ned_mps[1] * lookahead_unit_ned[1]
    )
    r_path = params["path_reward_scale"] * along_mps / params["path_speed_normalisation_mps"]
    return r_path * params["negative_multiplier"] if r_path < 0.0 else r_path


def colav_reward(
    params: dict[str, float], ray_angles_body_rad: np.ndarray, reading: RangefinderReading
) -> float:
    """r_colav of eq. 3.8 as coded in gym-auv (distance [m], negative), before lambda_, scale."""
    weights_R = angular_weights(ray_angles_body_rad, params["gamma_theta"])
    exponent_R = params["gamma_v_y"] * np.maximum(0.0, reading.radial_speed_mps) - params[
        "gamma_x"
    ] * np.asarray(reading.distances_m, dtype=float)
    closeness_penalty = float(np.dot(weights_R, np.exp(exponent_R)) / weights_R.sum())
    return -params["colav_reward_scale"] * params["colav_amplitude"] * closeness_penalty


def los_colav_reward(
    params: dict[str, float],
    velocity_ned_mps: np.ndarray,
    lookahead_unit_ned: np.ndarray,
    ray_angles_body_rad: np.ndarray,
    reading: RangefinderReading,
    collision: bool,
    reached_goal: bool,
) -> dict[str, float]:
    """Per-term reward of one step (keys ``REWARD_TERMS``); the step reward is their sum."""
    scale = params["reward_scale"]
    if collision:
        return {
            "path": 0.0,
            "colav": 0.0,
            "existence": 0.0,
            "goal": 0.0,
            "collision": scale * params["collision_reward"],
        }
    lam = params["lambda_"]
    terms = {
        "path": scale * lam * path_reward(params, velocity_ned_mps, lookahead_unit_ned),
        "colav": scale * (1.0 - lam) * colav_reward(params, ray_angles_body_rad, reading),
        "existence": scale * params["existence_reward"],
        "goal": scale * params["goal_reward"] if reached_goal else 0.0,
        "collision": 0.0,
    }
    for name, value in terms.items():
        if not math.isfinite(value):
            raise ValueError(f"reward term {name!r} is not finite ({value!r}); check the inputs")
    return terms
