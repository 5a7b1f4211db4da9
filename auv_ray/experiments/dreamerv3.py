"""RLlib's DreamerV3 as a third contender: a ``DreamerV3Config`` (RLlib's own code, nothing of it
copied) built from a sweep entry, on the flat vector observation.

The ``training`` section holds ``DreamerV3Config.training()`` keywords (``model_size`` XS .. XL,
``training_ratio``, ``batch_size_B``, ``batch_length_T``, ``horizon_H``, learning rates ...).
What RLlib's DreamerV3 cannot do here, each refused or said rather than worked around:

- it takes a flat vector (or an image alone), not the image + dense ``Dict`` observation: a sweep
  must give it ``observation: {vector: true}`` (refused in one line otherwise);
- its replay buffer is not in its checkpoints (RLlib 2.60 keeps it outside the saved state): a
  restored trial goes on with an empty replay, so a resumed DreamerV3 run is not the
  uninterrupted one (DreamerV2 and PPO resume exactly).
"""

from __future__ import annotations

import warnings
from typing import Any

with warnings.catch_warnings():  # its debugging module builds a CartPole at import, noisily
    warnings.simplefilter("ignore", UserWarning)
    from ray.rllib.algorithms.dreamerv3 import DreamerV3 as RLlibDreamerV3
    from ray.rllib.algorithms.dreamerv3 import DreamerV3Config

from auv_ray.config_rules import POSITIVE, POSITIVE_INT, OneOf, Range
from auv_ray.experiments.algorithm_config import apply_plan
from auv_ray.experiments.checkpoint_fallback import EarlierCheckpointOnFailure
from auv_ray.experiments.sweeps import ExperimentPlan, SweepConfigError


class DreamerV3(EarlierCheckpointOnFailure, RLlibDreamerV3):
    """RLlib's DreamerV3, falling back to an earlier checkpoint when one is corrupted."""


ALGORITHM_CLASS = DreamerV3
MODEL_SIZES = ("nano", "micro", "mini", "XXS", "XS", "S", "M", "L", "XL")

#: Allowed values of the ``training`` keys that RLlib leaves unchecked until it builds.
TRAINING_RULES = {
    "model_size": OneOf(MODEL_SIZES),
    "training_ratio": POSITIVE,  # replayed steps per env step
    "batch_size_B": POSITIVE_INT,
    "batch_length_T": POSITIVE_INT,
    "horizon_H": POSITIVE_INT,
    "gamma": Range(low=0.0, high=1.0, low_open=True),
    "gae_lambda": Range(low=0.0, high=1.0),
    "entropy_scale": Range(low=0.0),
    "world_model_lr": POSITIVE,
    "actor_lr": POSITIVE,
    "critic_lr": POSITIVE,
}


def trial_errors(config: DreamerV3Config) -> list[tuple[str, str]]:
    """A ``training_ratio`` that RLlib 2.60's DreamerV3 would not keep.

    Its measured training ratio stays 0 (it never counts trained steps), so after every sample of
    ``rollout_fragment_length`` x ``num_envs_per_env_runner`` env steps it replays
    ``training_ratio`` times that many steps in whole B x T batches, at least one: a ratio that
    is not a multiple of B x T per sample would train at a higher one, silently (ratio 32 with
    RLlib's one-step fragments trains at 1024).
    """
    replayed = config.batch_size_B * config.batch_length_T
    sampled = config.get_rollout_fragment_length() * config.num_envs_per_env_runner
    ratio = config.training_ratio
    wanted = ratio * sampled
    if wanted % replayed == 0:
        return []
    updates = -(-int(wanted) // replayed)  # whole batches, at least one
    return [
        (
            "training_ratio",
            f"= {ratio:g}: RLlib's DreamerV3 would train at {updates * replayed / sampled:g} "
            f"replayed steps per env step (whole batches of B x T = {replayed} after every "
            f"{sampled} sampled env steps); training_ratio x env_runners.rollout_fragment_length "
            f"x num_envs_per_env_runner must be a multiple of B x T (for {ratio:g}: "
            f"rollout_fragment_length {replayed / ratio:g})",
        )
    ]


def build_config(
    plan: ExperimentPlan, *, seed: Any, search_overrides: dict[str, Any] | None = None
) -> DreamerV3Config:
    """A ``DreamerV3Config`` for ``plan`` (``seed`` and overrides may be Tune search objects)."""
    where = f"{plan.sweep}[{plan.budget}].algorithms.dreamerv3"
    observation = plan.env_config.get("observation", {})
    if plan.env.startswith("auv_ray/") and not observation.get("vector", False):
        raise SweepConfigError(
            f"'{where}.env_config.observation.vector' must be true: RLlib's DreamerV3 takes a "
            f"flat vector, not the image + dense Dict observation (got {observation!r})"
        )
    return apply_plan(
        DreamerV3Config(algo_class=DreamerV3), plan, seed=seed, search_overrides=search_overrides
    )
