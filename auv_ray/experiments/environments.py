"""The env creator the sweeps train on: an auv_ray env (or any Gymnasium id), plus optional
fault injection.

``register_experiment_env(env_id)`` registers ``env_id`` with RLlib (``ray.tune.register_env``)
under the same name (``env_registration.register_rllib_envs`` does so for every auv_ray id). The
creator strips the experiment-only option ``fault_injection`` from the env config and wraps the
env when the option is present.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import gymnasium as gym

from auv_ray.envs import ENV_IDS
from auv_ray.experiments.env_registration import create_env
from auv_ray.experiments.fault_injection import (
    FAULT_INJECTION_KEY,
    FaultInjectionWrapper,
    validate_fault_config,
)


def split_env_config(env_config: Mapping[str, Any]) -> tuple[dict[str, Any], dict[str, Any] | None]:
    """(the env's own config, the fault-injection option or None)."""
    config = dict(env_config)
    fault = config.pop(FAULT_INJECTION_KEY, None)
    return config, (validate_fault_config(fault) if fault is not None else None)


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
