"""Registers every ``auv_ray/*`` environment with RLlib under its Gymnasium id.

RLlib finds envs by name through ``ray.tune.register_env``. The creator builds an :class:`AUVEnv`
from RLlib's env config (an ``EnvContext``, a dict subclass): its keys are the env's config keys
(``auv_ray.envs.config.default_config()``), plus an optional ``render_mode`` and the
experiment-only ``fault_injection`` option (``auv_ray.experiments.fault_injection``). The creator
seeds nothing; RLlib seeds each env through ``reset(seed=...)``. Registering does not start Ray.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from auv_ray.envs import ENV_IDS
from auv_ray.envs.auv_env import AUVEnv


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


def register_rllib_envs() -> list[str]:
    """``ray.tune.register_env(id, creator)`` for every id; returns the ids.

    The creator is the sweeps' own (``environments.experiment_env_creator``), so one name never
    maps to two different creators.
    """
    from auv_ray.experiments.environments import register_experiment_env

    for env_id in registered_env_ids():
        register_experiment_env(env_id)
    return registered_env_ids()
