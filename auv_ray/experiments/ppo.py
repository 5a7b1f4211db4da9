"""The PPO baseline: an RLlib ``PPOConfig`` built from a sweep entry.

RLlib's default encoder (an MLP) on the flat vector observation (dense + pooled rangefinder, as
in Meyer et al.); the sweep files hold Meyer's hyperparameters. ``num_env_runners`` is always
explicit (PPO's default of 2 remote runners never schedules on a 2-CPU machine) and ``lr`` is
always set (RLlib's default 5e-5 barely learns).
"""

from __future__ import annotations

import dataclasses
from typing import Any

from ray.rllib.algorithms.ppo import PPOConfig
from ray.rllib.core.rl_module.default_model_config import DefaultModelConfig

from auv_ray.config_rules import (
    FLAG,
    NON_NEGATIVE,
    POSITIVE,
    POSITIVE_INT,
    UNIT_INTERVAL,
    OrNone,
    OrSchedule,
    Range,
)
from auv_ray.experiments.algorithm_config import apply_plan
from auv_ray.experiments.exact_resume import ExactResumePPOLearner
from auv_ray.experiments.sweeps import ExperimentPlan, SweepConfigError
from auv_ray.experiments.trial_algorithms import PPO

ALGORITHM_CLASS = PPO  # RLlib's, remote runners' envs checkpointed, corrupt checkpoints skipped

#: Allowed values of the ``training`` keys that RLlib leaves unchecked (others: RLlib's own).
TRAINING_RULES = {
    "lr": OrSchedule(POSITIVE),
    "gamma": Range(low=0.0, high=1.0, low_open=True),  # discount γ
    "lambda_": UNIT_INTERVAL,  # GAE λ
    "num_epochs": POSITIVE_INT,
    "minibatch_size": POSITIVE_INT,
    "train_batch_size_per_learner": POSITIVE_INT,
    "train_batch_size": POSITIVE_INT,
    "clip_param": POSITIVE,  # ε of the clipped surrogate objective
    "vf_clip_param": POSITIVE,
    "vf_loss_coeff": NON_NEGATIVE,
    "entropy_coeff": OrSchedule(NON_NEGATIVE),
    "kl_coeff": NON_NEGATIVE,
    "kl_target": POSITIVE,
    "grad_clip": OrNone(POSITIVE),
    "use_kl_loss": FLAG,
    "use_gae": FLAG,
    "use_critic": FLAG,
}


def trial_errors(config: PPOConfig) -> list[tuple[str, str]]:
    """``(training key, what is wrong)`` for the settings that only make sense together."""
    minibatch, batch = config.minibatch_size, config.train_batch_size_per_learner
    if minibatch is not None and minibatch > batch:
        return [
            (
                "minibatch_size",
                f"= {minibatch}: must be <= train_batch_size_per_learner ({batch})",
            )
        ]
    return []


def build_config(
    plan: ExperimentPlan, *, seed: Any, search_overrides: dict[str, Any] | None = None
) -> PPOConfig:
    """A ``PPOConfig`` for ``plan`` (``seed`` and overrides may be Tune search objects)."""
    where = f"{plan.sweep}[{plan.budget}].algorithms.ppo"
    if "lr" not in plan.training and "lr" not in plan.search_space:
        raise SweepConfigError(f"'{where}.training.lr' must be set (RLlib's default is too small)")
    fields = {f.name for f in dataclasses.fields(DefaultModelConfig)}
    for key in plan.model:
        if key not in fields:
            raise SweepConfigError(
                f"unknown key '{where}.model.{key}' (allowed: DefaultModelConfig fields such as "
                "fcnet_hiddens, fcnet_activation, vf_share_layers)"
            )
    config = apply_plan(
        PPOConfig(algo_class=PPO), plan, seed=seed, search_overrides=search_overrides
    )
    config = config.learners(learner_class=ExactResumePPOLearner)  # KL coefficient checkpointed
    return config.rl_module(model_config=DefaultModelConfig(**plan.model))
