"""Building an env from an id and an env config: the one place every layer gets its envs from.

``create_env(id, config)`` builds an :class:`AUVEnv` from RLlib's env config (an ``EnvContext``, a
dict subclass): its keys are the env's config keys (``auv_ray.envs.config.default_config()``), plus
an optional ``render_mode``. ``make_experiment_env`` adds what only experiments know: other
Gymnasium ids (the config as keyword arguments) and the experiment-only option ``fault_injection``
(``auv_ray.experiments.fault_injection``), stripped from the env config here and nowhere else;
``evaluation_env_config`` drops a training run's episode limits. ``register_experiment_env(id)``
registers the creator with RLlib (``ray.tune.register_env``) under the same name;
``register_rllib_envs`` does so for every auv_ray id. Creators seed nothing (RLlib seeds each env
through ``reset(seed=...)``), and registering does not start Ray.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import gymnasium as gym

from auv_ray.envs import ENV_IDS
from auv_ray.envs.auv_env import AUVEnv
from auv_ray.envs.config import EPISODE_LIMIT_KEYS
from auv_ray.experiments.fault_injection import (
    FAULT_INJECTION_KEY,
    FaultInjectionWrapper,
    validate_fault_config,
)


def create_env(env_id: str, env_config: Mapping[str, Any] | None = None) -> AUVEnv:
    """Build the env registered as ``env_id`` from an RLlib env config (or a plain dict).

    Raises:
        KeyError: for an unknown ``env_id`` (the message lists the ids) or an unknown config key.
        ValueError: for a config value out of range (the message names the key).
    """
    if env_id not in ENV_IDS:
        raise KeyError(f"unknown auv_ray env id {env_id!r}; registered ids: {registered_env_ids()}")
    config = dict(env_config or {})
    render_mode = config.pop("render_mode", None)
    return AUVEnv(scenario=ENV_IDS[env_id], config=config, render_mode=render_mode)


def registered_env_ids() -> list[str]:
    """Every env id this package registers with Gymnasium and (``register_rllib_envs``) RLlib."""
    return sorted(ENV_IDS)


def split_env_config(env_config: Mapping[str, Any]) -> tuple[dict[str, Any], dict[str, Any] | None]:
    """(the env's own config, the fault-injection option or None)."""
    config = dict(env_config)
    fault = config.pop(FAULT_INJECTION_KEY, None)
    return config, (validate_fault_config(fault) if fault is not None else None)


def evaluation_env_config(
    env_config: Mapping[str, Any],
) -> tuple[dict[str, Any], dict[str, Any]]:
    """(the config to evaluate on, the episode limits removed from ``env_config``).

    Evaluations run the task as defined: a checkpoint's env config may carry episode limits
    for training (``training_episode_limits`` of a sweep), which are dropped here, so the env
    falls back to its own (``default_config()``: 2000 steps, return floor -2000).
    """
    config = dict(env_config)
    removed = {key: config.pop(key) for key in EPISODE_LIMIT_KEYS if key in config}
    return config, removed


def make_experiment_env(
    env_id: str, env_config: Mapping[str, Any], *, inject_faults: bool = True
) -> gym.Env:
    """The env ``env_id`` (auv_ray ids with their config dict, other Gymnasium ids with the
    config as keyword arguments), wrapped with fault injection when configured and wanted."""
    config, fault = split_env_config(env_config)
    env = create_env(env_id, config) if env_id in ENV_IDS else gym.make(env_id, **config)
    if fault is not None and inject_faults:
        env = FaultInjectionWrapper(env, **fault)
    return env


def experiment_env_creator(env_id: str) -> Callable[[Mapping[str, Any]], gym.Env]:
    """An RLlib env creator for ``env_id`` (takes RLlib's EnvContext / dict)."""

    def create(env_config: Mapping[str, Any]) -> gym.Env:
        return make_experiment_env(env_id, env_config)

    return create


def register_experiment_env(env_id: str) -> str:
    """Register ``env_id`` with RLlib; returns the name to put in ``config.environment``."""
    from ray.tune import register_env

    register_env(env_id, experiment_env_creator(env_id))
    return env_id


def register_rllib_envs() -> list[str]:
    """``ray.tune.register_env(id, creator)`` for every auv_ray id; returns the ids.

    The creator is the sweeps' own (:func:`experiment_env_creator`), so one name never maps to
    two different creators.
    """
    for env_id in registered_env_ids():
        register_experiment_env(env_id)
    return registered_env_ids()
