"""Recompute the rewards of recorded episodes under any reward parameters, without re-simulating.

The environment's reward is a pure function of per-step inputs (``los_colav_reward``); a recording
stores those inputs, so a new parameter set is evaluated by calling the same function on them.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from auv_ray.envs.rangefinder import RangefinderReading
from auv_ray.envs.reward import los_colav_reward, reward_params, validate_reward_params
from auv_ray.interpret.recording import EpisodeRecording


def resolve_reward_params(
    base: Mapping[str, float] | None = None,
    preset: str | None = None,
    overrides: Mapping[str, float] | None = None,
) -> dict[str, float]:
    """Parameters from a named preset (or ``base``, e.g. a recording's own), then ``overrides``.

    Validated by the env's own rules; raises ``ValueError`` naming the preset or parameter and
    what is allowed.
    """
    try:
        if preset is not None:
            params = reward_params(preset)
        elif base is not None:
            params = dict(base)
        else:
            raise ValueError("resolve_reward_params needs a preset name or base parameters")
        params.update(overrides or {})
        validate_reward_params(params)
    except KeyError as error:
        raise ValueError(str(error.args[0])) from error
    return params


def parse_overrides(assignments: list[str]) -> dict[str, float]:
    """``["gamma_x=0.2", ...]`` -> ``{"gamma_x": 0.2}`` with a clear error on a malformed item."""
    overrides: dict[str, float] = {}
    for item in assignments:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ValueError(f"--set expects key=value, got {item!r}")
        try:
            overrides[key.strip()] = float(value)
        except ValueError as error:
            raise ValueError(f"--set {key.strip()} needs a number, got {value!r}") from error
    return overrides


def recompute_rewards(
    recording: EpisodeRecording, params: Mapping[str, float]
) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """Per-step rewards ``[T]``, per-term rewards ``[T, K]`` and the term names under ``params``."""
    params = dict(params)
    rewards_T = np.empty(recording.n_steps)
    term_rows: list[list[float]] = []
    names: list[str] | None = None
    for t in range(recording.n_steps):
        reading = RangefinderReading(
            distances_m=recording.distances_m[t],
            radial_speed_mps=recording.radial_speed_mps[t],
            lateral_speed_mps=recording.lateral_speed_mps[t],
            hit_index=recording.hit_index[t],
        )
        terms = los_colav_reward(
            params,
            recording.velocity_ned_mps[t],
            recording.lookahead_unit_ned[t],
            recording.ray_angles_body_rad,
            reading,
            bool(recording.collision[t]),
            bool(recording.reached_goal[t]),
        )
        if names is None:
            names = list(terms)
        term_rows.append([float(terms[name]) for name in names])
        rewards_T[t] = sum(term_rows[-1])
    return rewards_T, np.asarray(term_rows).reshape(recording.n_steps, -1), list(names or [])


def first_truncation_step(rewards_T: np.ndarray, min_cumulative_reward: float) -> int | None:
    """The step at which the env would truncate the episode for a too-low return, else None."""
    below = np.flatnonzero(np.cumsum(rewards_T) < min_cumulative_reward)
    return int(below[0]) if below.size else None
