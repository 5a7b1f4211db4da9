"""The environment's configuration: one JSON-serialisable nested dict, validated at construction.

``default_config()`` returns the defaults (units in the comments). ``resolve_config(user)``
deep-merges a user dict over them and validates every leaf: an unknown key raises
:class:`ConfigKeyError`, a value of the wrong type or out of range raises
:class:`ConfigValueError`; both name the full dotted key and what is allowed. The reward section
accepts a ``preset`` name plus overrides of any parameter of that preset (ranges come from
``auv_ray.envs.reward.REWARD_PARAM_RANGES``).
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from typing import Any

from auv_ray.config_rules import FLAG, OneOf, Range, Rule
from auv_ray.envs import reward
from auv_ray.envs.navigation import LOOKAHEAD_MODES
from auv_ray.envs.reward import DEFAULT_REWARD_PRESET, REWARD_PARAM_RANGES, REWARD_PRESETS

# The keys that end an episode before the goal or a collision (truncation). Training may set
# them tighter (a sweep's ``training_episode_limits``); evaluations use the defaults below.
EPISODE_LIMIT_KEYS = ("max_episode_steps", "min_cumulative_reward")


class ConfigKeyError(KeyError):
    """A configuration key that the environment does not know."""

    def __str__(self) -> str:
        return str(self.args[0]) if self.args else ""


class ConfigValueError(ValueError):
    """A configuration value of the wrong type or outside its allowed range."""


def default_config() -> dict[str, Any]:
    """The default environment configuration (the thesis training task), as a fresh nested dict."""
    return {
        "scenario": {
            "n_moving_obstacles": 17,  # moving vessels per random episode
            "n_static_obstacles": 11,  # static circles per random episode
            "static_radius_mean_m": 30.0,  # Poisson mean of a circle radius [m]
            "vessel_width_mean_m": 10.0,  # Poisson mean of a moving vessel's width [m]
            "vessel_speed_min_mps": 1.0,  # moving vessel speed ~ U(min, max) [m/s]
            "vessel_speed_max_mps": 3.0,
            "static_lateral_std_m": 250.0,  # std of a circle's offset from the path [m]
            "vessel_lateral_std_m": 500.0,  # std of a vessel's spawn offset from the path [m]
            "path_radius_m": 400.0,  # random path's start and end distance from the origin [m]
            "start_offset_m": 25.0,  # own start = path start + U(-a, a) per axis [m]
        },
        "max_episode_steps": 2000,  # truncation after this many 1 s steps
        "min_cumulative_reward": -2000.0,  # truncation when the raw return falls below this
        "goal_distance_m": 5.0,  # goal reached within this distance of the path end [m]
        "goal_progress": 0.99,  # ... or when the progress s/L reaches this fraction
        "lookahead_m": 150.0,  # look-ahead distance Delta [m]
        "lookahead_mode": "path",  # "path": p(s_bar + Delta) (thesis); "tangent": on the tangent
        "observation": {
            "image": True,  # 64x64x3 uint8 ego-centric image under key "image"
            "lidar": False,  # [3, n_rays] closeness and obstacle velocities under key "lidar"
            "vector": False,  # flat Box: dense + pooled rangefinder (PPO); overrides image/lidar
            "n_sectors": 9,  # sectors of the pooled rangefinder in vector mode
        },
        "rangefinder": {
            "n_rays": 256,  # rays over 360 degrees
            "range_m": 150.0,  # maximum range [m]
        },
        "reward": {
            "preset": DEFAULT_REWARD_PRESET,  # a name in auv_ray.envs.reward.REWARD_PRESETS
        },
        "render": {
            "width_px": 720,  # full-scene frame width [px]
            "height_px": 600,  # full-scene frame height [px]
            "fps": 30,  # frames per second of the human window
        },
    }


def _ints(low: int, high: int) -> Range:
    return Range(low=low, high=high, integer=True)


def _numbers(low: float, high: float) -> Range:
    return Range(low=low, high=high)


# The allowed values of every leaf (``auv_ray.config_rules``); the bounds are finite, so an
# infinite or NaN value is refused too.
SCHEMA: dict[str, Rule] = {
    "scenario.n_moving_obstacles": _ints(0, 1000),
    "scenario.n_static_obstacles": _ints(0, 1000),
    "scenario.static_radius_mean_m": _numbers(1.0, 500.0),
    "scenario.vessel_width_mean_m": _numbers(1.0, 200.0),
    "scenario.vessel_speed_min_mps": _numbers(0.0, 20.0),
    "scenario.vessel_speed_max_mps": _numbers(0.0, 20.0),
    "scenario.static_lateral_std_m": _numbers(0.0, 5000.0),
    "scenario.vessel_lateral_std_m": _numbers(0.0, 5000.0),
    "scenario.path_radius_m": _numbers(50.0, 5000.0),
    "scenario.start_offset_m": _numbers(0.0, 200.0),
    "max_episode_steps": _ints(1, 1_000_000),
    "min_cumulative_reward": _numbers(-1e12, 0.0),
    "goal_distance_m": _numbers(0.0, 1000.0),
    "goal_progress": _numbers(0.0, 1.0),
    "lookahead_m": _numbers(1.0, 5000.0),
    "lookahead_mode": OneOf(LOOKAHEAD_MODES),
    "observation.image": FLAG,
    "observation.lidar": FLAG,
    "observation.vector": FLAG,
    "observation.n_sectors": _ints(1, 256),
    "rangefinder.n_rays": _ints(4, 4096),
    "rangefinder.range_m": _numbers(1.0, 5000.0),
    "reward.preset": OneOf(tuple(REWARD_PRESETS)),
    "render.width_px": _ints(64, 8192),
    "render.height_px": _ints(64, 8192),
    "render.fps": _ints(1, 240),
}


def resolve_config(user: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """Deep-merge ``user`` over :func:`default_config` and validate the result.

    Raises:
        ConfigKeyError: a key that is not part of the configuration (the message names it).
        ConfigValueError: a value of the wrong type or out of range (the message names the
            dotted key and the allowed values).
    """
    config = default_config()
    if user is not None:
        if not isinstance(user, Mapping):
            raise ConfigValueError(f"env config must be a dict, got {type(user).__name__}")
        _merge_into(config, user, prefix="")
    for dotted, rule in SCHEMA.items():
        _validate_leaf(dotted, _get(config, dotted), rule)
    _validate_reward(config["reward"])
    scenario = config["scenario"]
    if scenario["vessel_speed_min_mps"] > scenario["vessel_speed_max_mps"]:
        raise ConfigValueError(
            "scenario.vessel_speed_min_mps must be <= scenario.vessel_speed_max_mps, got "
            f"{scenario['vessel_speed_min_mps']} > {scenario['vessel_speed_max_mps']}"
        )
    return config


def reward_params(config: Mapping[str, Any]) -> dict[str, float]:
    """The reward parameters of a resolved config: its preset with the overrides applied."""
    section = dict(config["reward"])
    preset = section.pop("preset")
    return reward.reward_params(preset, **{k: float(v) for k, v in section.items()})


def _merge_into(base: dict[str, Any], user: Mapping[str, Any], prefix: str) -> None:
    for key, value in user.items():
        dotted = f"{prefix}{key}"
        if prefix == "reward." and key != "preset":
            base[key] = copy.deepcopy(value)
            continue
        if key not in base:
            raise ConfigKeyError(
                f"unknown env config key '{dotted}'; allowed keys here: {sorted(base)}"
            )
        if isinstance(base[key], dict):
            if not isinstance(value, Mapping):
                raise ConfigValueError(
                    f"env config '{dotted}' must be a dict with keys {sorted(base[key])}, "
                    f"got {value!r}"
                )
            _merge_into(base[key], value, prefix=f"{dotted}.")
        else:
            base[key] = copy.deepcopy(value)


def _get(config: Mapping[str, Any], dotted: str) -> Any:
    node: Any = config
    for part in dotted.split("."):
        node = node[part]
    return node


def _validate_leaf(dotted: str, value: Any, rule: Rule) -> None:
    problem = rule.problem(value)
    if problem:
        raise ConfigValueError(f"env config '{dotted}' {problem}, got {value!r}")


def _validate_reward(reward: Mapping[str, Any]) -> None:
    for key, value in reward.items():
        if key == "preset":
            continue
        if key not in REWARD_PARAM_RANGES:
            raise ConfigKeyError(
                f"unknown env config key 'reward.{key}'; allowed: 'preset' and "
                f"{sorted(REWARD_PARAM_RANGES)}"
            )
        _validate_leaf(f"reward.{key}", value, REWARD_PARAM_RANGES[key])
