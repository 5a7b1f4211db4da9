"""DreamerV2 runs: a ``DreamerV2Config`` built from a sweep entry.

The ``training`` section holds ``DreamerV2Config.training()`` keywords (model size, batch shape,
learning rates, KL balancing, training ratio ...); ``model`` entries override single model
settings in the RLModule's ``model_config``.
"""

from __future__ import annotations

from typing import Any

from auv_ray.algorithms.dreamerv2 import DreamerV2Config
from auv_ray.algorithms.dreamerv2.settings import SETTINGS
from auv_ray.experiments.algorithm_config import apply_plan
from auv_ray.experiments.sweeps import ExperimentPlan
from auv_ray.experiments.threads import torch_threads
from auv_ray.experiments.trial_algorithms import DreamerV2

ALGORITHM_CLASS = DreamerV2  # ours, corrupt checkpoints skipped (trial_algorithms)
#: Allowed values of the ``training`` keys: the DreamerV2 settings' own rules.
TRAINING_RULES = {name: setting.rule for name, setting in SETTINGS.items()}


def trial_errors(config: DreamerV2Config) -> list[tuple[str, str]]:
    """None beyond ``DreamerV2Config.validate()``, which names the settings that clash."""
    return []


def build_config(
    plan: ExperimentPlan, *, seed: Any, search_overrides: dict[str, Any] | None = None
) -> DreamerV2Config:
    """A ``DreamerV2Config`` for ``plan`` (``seed`` and overrides may be Tune search objects).

    The learners' torch thread count defaults to ``$AUV_RAY_TORCH_THREADS`` (1 without it), so
    that remote learners (``num_learners >= 1``) take it as the trial's own process does; a
    ``torch_num_threads`` in the sweep's ``training`` section wins.
    """
    base = DreamerV2Config(algo_class=DreamerV2).training(torch_num_threads=torch_threads())
    config = apply_plan(base, plan, seed=seed, search_overrides=search_overrides)
    if plan.model:
        config = config.rl_module(model_config=dict(plan.model))
    return config
