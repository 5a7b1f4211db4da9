"""The env creator the sweeps train on: the registered Gymnasium env, plus optional fault injection.

``register_experiment_env(env_id)`` registers ``env_id`` with RLlib (``ray.tune.register_env``)
under the same name. The creator strips the experiment-only option ``fault_injection`` from the
env config, builds ``gym.make(env_id, config=...)`` and wraps it when the option is present.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import gymnasium as gym

import auv_ray  # noqa: F401  (registers the auv_ray/* Gymnasium ids in every worker process)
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


def make_experiment_env(env_id: str, env_config: Mapping[str, Any]) -> gym.Env:
    """``gym.make(env_id, config=...)``, wrapped with fault injection when configured."""
    config, fault = split_env_config(env_config)
    env = gym.make(env_id, config=config)
    if fault is not None:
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
