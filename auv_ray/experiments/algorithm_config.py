"""Turn an :class:`~auv_ray.experiments.sweeps.ExperimentPlan` into an RLlib ``AlgorithmConfig``.

The sweep's sections map one to one onto the builder methods (``env_runners``, ``learners``,
``training``); their keys are checked against the method's signature so a typo is reported with
the dotted key and the allowed names instead of surfacing deep inside RLlib.
"""

from __future__ import annotations

import inspect
from typing import Any, TypeVar

from ray.rllib.algorithms.algorithm_config import AlgorithmConfig

from auv_ray.experiments.callbacks import RECENT_EPISODES, EnvMetricsCallback
from auv_ray.experiments.exact_resume import ExactResumeEnvRunner
from auv_ray.experiments.sweeps import ExperimentPlan, SweepConfigError

_Config = TypeVar("_Config", bound=AlgorithmConfig)


def builder_keywords(config: AlgorithmConfig, method_name: str) -> set[str]:
    """Keyword arguments ``config.<method_name>()`` accepts, its base classes' included."""
    keywords: set[str] = set()
    for cls in type(config).__mro__:
        method = cls.__dict__.get(method_name)
        if method is None:
            continue
        keywords |= {
            name
            for name, p in inspect.signature(method).parameters.items()
            if p.kind in (inspect.Parameter.KEYWORD_ONLY, inspect.Parameter.POSITIONAL_OR_KEYWORD)
        }
    return keywords - {"self"}


def checked_section(
    config: AlgorithmConfig, method_name: str, section: dict[str, Any], where: str
) -> dict[str, Any]:
    """``section`` unchanged if every key is a keyword of the builder; else a one-line error."""
    allowed = builder_keywords(config, method_name)
    for key in section:
        if key not in allowed:
            close = sorted(k for k in allowed if key[:4] in k)[:8]
            hint = f" (similar: {', '.join(close)})" if close else ""
            raise SweepConfigError(
                f"unknown key '{where}.{key}': not a keyword of "
                f"{type(config).__name__}.{method_name}(){hint}"
            )
    return section


def apply_plan(
    config: _Config,
    plan: ExperimentPlan,
    *,
    seed: Any,
    search_overrides: dict[str, Any] | None = None,
) -> _Config:
    """Apply the parts every algorithm shares: env, runners, learners, training, seed, callbacks.

    ``seed`` and the ``search_overrides`` values may be Tune search objects (``tune.grid_search``).
    """
    where = f"{plan.sweep}[{plan.budget}].algorithms.{plan.algorithm}"
    training = {**plan.training, **(search_overrides or {})}
    reporting = {
        "metrics_num_episodes_for_smoothing": RECENT_EPISODES,
        **checked_section(config, "reporting", plan.reporting, f"{where}.reporting"),
    }
    config = (
        config.environment(plan.env, env_config=plan.training_env_config)
        .env_runners(
            **checked_section(config, "env_runners", plan.env_runners, f"{where}.env_runners")
        )
        .env_runners(env_runner_cls=ExactResumeEnvRunner)  # envs and RNGs in the checkpoints
        .learners(**checked_section(config, "learners", plan.learners, f"{where}.learners"))
        .training(**checked_section(config, "training", training, f"{where}.training"))
        .callbacks(EnvMetricsCallback)
        .reporting(**reporting)
        .debugging(seed=seed, log_level="WARN")
    )
    return config
