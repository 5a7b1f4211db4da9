"""DreamerV2 (Hafner et al., "Mastering Atari with Discrete World Models", ICLR 2021) on RLlib.

``DreamerV2Config`` holds the hyperparameters (official DreamerV2 configs.yaml defaults;
paper Table D.1 and thesis Table 3.7 values are noted where they differ) and ``DreamerV2``
runs the loop of the official ``train.py``:

1. Prefill: ``prefill_steps`` env steps with uniformly random actions into the replay.
2. Then, repeatedly: sample ``rollout_fragment_length`` steps per env with the policy, and run
   the gradient updates owed by the schedule, either a ``training_ratio`` (replayed
   ``B·L`` rows per regular env step, DreamerV3 style) or ``train_steps`` updates every
   ``train_every`` env steps (DreamerV2 style). Prefill steps are not counted, and the counters
   are restored with a checkpoint, so a restored run owes no burst of catch-up updates.
3. After updates, the new weights are synced to all EnvRunners.
"""

from __future__ import annotations

import inspect
import logging
import math
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from ray.rllib.algorithms.algorithm import Algorithm
from ray.rllib.algorithms.algorithm_config import AlgorithmConfig, NotProvided
from ray.rllib.connectors.common.add_states_from_episodes_to_batch import (
    AddStatesFromEpisodesToBatch,
)
from ray.rllib.core.rl_module.rl_module import RLModuleSpec
from ray.rllib.execution.rollout_ops import synchronous_parallel_sample
from ray.rllib.policy.sample_batch import SampleBatch
from ray.rllib.utils.metrics import (
    ENV_RUNNER_RESULTS,
    LEARNER_RESULTS,
    NUM_ENV_STEPS_SAMPLED_LIFETIME,
)

from auv_ray.algorithms.dreamerv2.connectors import AddIsFirstToBatch
from auv_ray.algorithms.dreamerv2.loss_config import DreamerV2LossConfig
from auv_ray.algorithms.dreamerv2.model_sizes import MODEL_SIZE_FIELDS
from auv_ray.algorithms.dreamerv2.replay import DreamerReplayBuffer
from auv_ray.algorithms.dreamerv2.replay_budget import available_memory_bytes, check_replay_memory
from auv_ray.algorithms.dreamerv2.settings import (
    DEFAULT_TRAIN_EVERY,
    LOSS_SETTINGS,
    SETTINGS,
    setting_errors,
)
from auv_ray.algorithms.dreamerv2.spaces import check_spaces

logger = logging.getLogger(__name__)

_COUNTER_KEYS = (
    "prefill_env_steps",
    "regular_env_steps",
    "num_updates",
    "replayed_steps",
    "pretrain_updates",
)
_ALGO_STATE_KEY = "dreamerv2"


class DreamerV2Config(AlgorithmConfig):
    """Configuration of the DreamerV2 algorithm (builder style).

    Example::

        config = (
            DreamerV2Config()
            .environment("Pendulum-v1")
            .env_runners(num_env_runners=0, num_envs_per_env_runner=1)
            .training(model_size="small", batch_size_B=16, batch_length_L=50, training_ratio=64)
        )
        algo = config.build_algo()
    """

    def __init__(self, algo_class=None):
        super().__init__(algo_class=algo_class or DreamerV2)
        for name, setting in SETTINGS.items():
            setattr(self, name, setting.fresh_default())
        # RLlib settings that Dreamer fixes or defaults differently.
        self.lr = None
        self.train_batch_size = None
        self.num_env_runners = 0
        self.rollout_fragment_length = 10
        self.min_sample_timesteps_per_iteration = 1000
        self.metrics_num_episodes_for_smoothing = 10

    @property
    def schedule(self) -> tuple[str, float]:
        """``("ratio", training_ratio)`` or ``("every", train_every)`` (default: every 5)."""
        if self.training_ratio is not None:
            return "ratio", float(self.training_ratio)
        every = self.train_every if self.train_every is not None else DEFAULT_TRAIN_EVERY
        return "every", float(every)

    def training(self, **kwargs) -> DreamerV2Config:
        """Sets DreamerV2 hyperparameters (the keywords of ``SETTINGS``); other keywords go to
        RLlib's ``AlgorithmConfig.training``."""
        ours = {k: kwargs.pop(k) for k in list(kwargs) if k in SETTINGS}
        super().training(**kwargs)
        for key, value in ours.items():
            if value is not NotProvided:
                setattr(self, key, value)
        return self

    # The keywords, one per setting, as a signature (help(), and the sweep files' key checks).
    training.__signature__ = inspect.Signature(
        [
            inspect.Parameter("self", inspect.Parameter.POSITIONAL_OR_KEYWORD),
            *(
                inspect.Parameter(name, inspect.Parameter.KEYWORD_ONLY, default=NotProvided)
                for name in SETTINGS
            ),
            inspect.Parameter("kwargs", inspect.Parameter.VAR_KEYWORD),
        ],
        return_annotation="DreamerV2Config",
    )

    def _loss_values(self) -> dict:
        """The loss fields as set on this config ("auto" actor_grad stays unresolved)."""
        return {field: getattr(self, name) for field, name in LOSS_SETTINGS.items()}

    def loss_config(self) -> DreamerV2LossConfig:
        """The typed loss hyperparameters (raises ``ValueError`` naming a bad setting)."""
        return DreamerV2LossConfig(**self._loss_values())

    def validate(self) -> None:
        super().validate()
        errors = self._dreamer_errors()
        if errors:
            self._value_error("DreamerV2Config: " + "; ".join(errors))

    def _dreamer_errors(self) -> list[str]:
        """Every incoherent DreamerV2 setting, each named with what is allowed."""
        errors = setting_errors({name: getattr(self, name) for name in SETTINGS})
        for check in (
            self._model_errors,
            self._schedule_errors,
            self._batch_errors,
            self._rllib_errors,
        ):
            errors.extend(check())
        return errors

    def _model_errors(self) -> list[str]:
        if not isinstance(self.model_overrides, dict):
            return []  # reported by setting_errors
        unknown = sorted(set(self.model_overrides) - set(MODEL_SIZE_FIELDS))
        if unknown:
            return [
                f"model_overrides keys {unknown} are unknown; allowed: "
                f"{', '.join(MODEL_SIZE_FIELDS)}"
            ]
        return []

    def _schedule_errors(self) -> list[str]:
        if self.training_ratio is not None and self.train_every is not None:
            return [
                f"training_ratio={self.training_ratio} and train_every={self.train_every} are "
                "both set; set one of them (the other None)"
            ]
        return []

    def _batch_errors(self) -> list[str]:
        counts = ("batch_size_B", "batch_length_L", "prefill_steps", "replay_capacity")
        if setting_errors({name: getattr(self, name) for name in counts}):
            return []  # reported by setting_errors
        rows = self.batch_size_B * self.batch_length_L
        errors = []
        if self.prefill_steps < rows:
            errors.append(
                f"prefill_steps={self.prefill_steps} must be >= batch_size_B·batch_length_L "
                f"= {rows} so that the first batch can be sampled"
            )
        if self.replay_capacity < rows:
            errors.append(
                f"replay_capacity={self.replay_capacity} must be >= "
                f"batch_size_B·batch_length_L = {rows}"
            )
        if self.num_learners > 1 and self.batch_size_B % self.num_learners:
            errors.append(
                f"batch_size_B={self.batch_size_B} must be divisible by "
                f"num_learners={self.num_learners}"
            )
        return errors

    def _rllib_errors(self) -> list[str]:
        """RLlib settings that DreamerV2 fixes, and the declared spaces."""
        errors = []
        if self.is_multi_agent:
            errors.append("multi-agent setups are not supported (single-agent only)")
        if self.train_batch_size is not None:
            errors.append("train_batch_size must stay None; use batch_size_B and batch_length_L")
        if getattr(self, "replay_buffer_config", None):
            errors.append(
                "replay_buffer_config must stay empty; DreamerV2 owns its replay "
                "(replay_capacity, store_replay_in_checkpoint)"
            )
        if self.rollout_fragment_length == "auto" or int(self.rollout_fragment_length) < 1:
            errors.append(
                "rollout_fragment_length must be an int >= 1 (env steps per env per sample)"
            )
        if not self.normalize_actions:
            errors.append("normalize_actions must stay True: the actor emits actions in [-1, 1]")
        if self.observation_space is not None and self.action_space is not None:
            errors.extend(check_spaces(self.observation_space, self.action_space))
        return errors

    def get_default_rl_module_spec(self) -> RLModuleSpec:
        from auv_ray.algorithms.dreamerv2.dreamerv2_rl_module import DreamerV2TorchRLModule

        return RLModuleSpec(module_class=DreamerV2TorchRLModule, catalog_class=None)

    def get_default_learner_class(self):
        from auv_ray.algorithms.dreamerv2.dreamerv2_learner import DreamerV2TorchLearner

        return DreamerV2TorchLearner

    @property
    def _model_config_auto_includes(self) -> dict[str, Any]:
        return super()._model_config_auto_includes | {
            "model_size": self.model_size,
            "model_overrides": dict(self.model_overrides),
            "seed": None if self.seed is None else int(self.seed),
            "expl_noise": float(self.expl_noise),
            # Plain values (Tune may hold search objects here); the RLModule types them once.
            "dreamer_loss": self._loss_values(),
        }

    def build_env_to_module_connector(self, env, spaces=None, device=None):
        connector = super().build_env_to_module_connector(env, spaces, device)
        if self.add_default_connectors_to_env_to_module_pipeline:
            connector.insert_before(AddStatesFromEpisodesToBatch, AddIsFirstToBatch())
        return connector


class DreamerV2(Algorithm):
    """DreamerV2 Algorithm: random prefill, then sample / train on ``[B, L]`` replay windows."""

    @classmethod
    def get_default_config(cls) -> DreamerV2Config:
        return DreamerV2Config()

    def setup(self, config: DreamerV2Config) -> None:
        if config.torch_num_threads:
            torch.set_num_threads(config.torch_num_threads)
        super().setup(config)
        if self.local_replay_buffer is not None:
            raise ValueError("DreamerV2 must not create RLlib's local_replay_buffer")
        observation_space, action_space = self._env_spaces()
        errors = check_spaces(observation_space, action_space)
        if errors:
            raise ValueError("DreamerV2: " + "; ".join(errors))
        memory = available_memory_bytes() if config.replay_memory_check else None
        check_replay_memory(
            config.replay_capacity, observation_space, action_space, available_bytes=memory
        )
        self.replay_buffer = DreamerReplayBuffer(
            observation_space,
            action_space,
            capacity=config.replay_capacity,
            seed=None if config.seed is None else int(config.seed) + 7919,
        )
        self._counters = dict.fromkeys(_COUNTER_KEYS, 0)
        self._refill_rows = 0  # > 0 after restoring a checkpoint that holds no replay
        self._seed_env_runner_modules()

    def _seed_env_runner_modules(self) -> None:
        """Gives every EnvRunner's module and random-action space its own seeded stream.

        RLlib seeds the envs' resets but not the action space that ``random_actions=True``
        samples from; both are seeded here from ``config.seed`` and the worker index.
        """
        if self.config.seed is None:
            return
        base = int(self.config.seed)

        def reseed(env_runner) -> None:
            seed = base + 1000 * (env_runner.worker_index + 1)
            if getattr(env_runner, "module", None) is not None:
                env_runner.module.reseed(seed)
            if getattr(env_runner, "env", None) is not None:
                env_runner.env.action_space.seed(seed)

        self.env_runner_group.foreach_env_runner(reseed, local_env_runner=True)

    def _env_spaces(self) -> tuple[gym.Space, gym.Space]:
        spaces = self.env_runner_group.get_spaces()
        return spaces["__env_single__"]

    # ----------------------------------------------------------------- loop
    def training_step(self) -> None:
        cfg: DreamerV2Config = self.config
        if self._counters["prefill_env_steps"] < cfg.prefill_steps:
            self._prefill()
        if self._refill_rows:
            self._refill()
        if self._counters["pretrain_updates"] < cfg.pretrain_updates:
            self._pretrain()
        steps_per_round = (
            int(cfg.rollout_fragment_length)
            * cfg.num_envs_per_env_runner
            * max(1, cfg.num_env_runners)
        )
        sampled = self._sample(steps_per_round, random_actions=False)
        self._counters["regular_env_steps"] += sampled
        owed = self._updates_owed()
        for _ in range(owed):
            self._update_once()
        if owed:
            self.env_runner_group.sync_weights(
                from_worker_or_learner_group=self.learner_group, inference_only=True
            )
        self._log_counters(owed)

    def _prefill(self) -> None:
        logger.info("DreamerV2 prefill: %d random env steps", self.config.prefill_steps)
        while self._counters["prefill_env_steps"] < self.config.prefill_steps:
            remaining = self.config.prefill_steps - self._counters["prefill_env_steps"]
            self._counters["prefill_env_steps"] += self._sample(remaining, random_actions=True)

    def _pretrain(self) -> None:
        """The official ``pretrain`` burst: updates on the prefill data before acting."""
        remaining = self.config.pretrain_updates - self._counters["pretrain_updates"]
        logger.info("DreamerV2 pretrain: %d updates on the prefill data", remaining)
        for _ in range(remaining):
            self._update_once()
            self._counters["pretrain_updates"] += 1
        self.env_runner_group.sync_weights(
            from_worker_or_learner_group=self.learner_group, inference_only=True
        )

    def _refill(self) -> None:
        logger.warning(
            "DreamerV2: the checkpoint held no replay; refilling %d rows with random "
            "actions before training resumes",
            self._refill_rows,
        )
        while self.replay_buffer.get_num_timesteps() < self._refill_rows:
            remaining = self._refill_rows - self.replay_buffer.get_num_timesteps()
            self._counters["prefill_env_steps"] += self._sample(remaining, random_actions=True)
        self._refill_rows = 0

    def _sample(self, num_env_steps: int, random_actions: bool) -> int:
        episodes, env_runner_results = synchronous_parallel_sample(
            worker_set=self.env_runner_group,
            max_env_steps=num_env_steps,
            sample_timeout_s=self.config.sample_timeout_s,
            random_actions=random_actions,
            _uses_new_env_runners=True,
            _return_metrics=True,
        )
        self.metrics.aggregate(env_runner_results, key=ENV_RUNNER_RESULTS)
        return self.replay_buffer.add(episodes, actions_in_env_space=random_actions)

    def _updates_owed(self) -> int:
        """Updates due for the regular (non-prefill) env steps, minus those already done
        (pretrain updates are extra and not subtracted)."""
        mode, value = self.config.schedule
        env_steps = self._counters["regular_env_steps"]
        if mode == "ratio":
            rows = self.config.batch_size_B * self.config.batch_length_L
            due = math.floor(value * env_steps / rows + 1e-9)
        else:
            due = int(env_steps // value) * self.config.train_steps
        scheduled = self._counters["num_updates"] - self._counters["pretrain_updates"]
        return max(0, due - scheduled)

    def _update_once(self) -> None:
        cfg = self.config
        sample = self.replay_buffer.sample(cfg.batch_size_B, cfg.batch_length_L)
        learner_results = self.learner_group.update(
            batch=SampleBatch(flatten_batch(sample)).as_multi_agent(),
            timesteps={
                NUM_ENV_STEPS_SAMPLED_LIFETIME: self.metrics.peek(
                    (ENV_RUNNER_RESULTS, NUM_ENV_STEPS_SAMPLED_LIFETIME), default=0
                )
            },
        )
        self.metrics.aggregate(learner_results, key=LEARNER_RESULTS)
        self._counters["num_updates"] += 1
        self._counters["replayed_steps"] += cfg.batch_size_B * cfg.batch_length_L

    def _log_counters(self, updates_this_step: int) -> None:
        c = self._counters
        regular = c["regular_env_steps"]
        self.metrics.log_dict(
            {
                "replay_num_rows": self.replay_buffer.get_num_timesteps(),
                "replay_num_episodes": self.replay_buffer.get_num_episodes(),
                "replay_num_bytes": self.replay_buffer.get_num_bytes(),
                "num_env_steps_prefill": c["prefill_env_steps"],
                "num_env_steps_regular": regular,
                "num_env_steps_total": regular + c["prefill_env_steps"],
                "num_updates_lifetime": c["num_updates"],
                "num_pretrain_updates": c["pretrain_updates"],
                "num_replayed_steps_lifetime": c["replayed_steps"],
                "actual_training_ratio": c["replayed_steps"] / regular if regular else 0.0,
            },
            window=1,
        )
        self.metrics.log_value("num_updates", updates_this_step, reduce="sum")

    # ----------------------------------------------------------- checkpoint
    def get_state(self, components=None, *, not_components=None, **kwargs) -> dict:
        state = super().get_state(components, not_components=not_components, **kwargs)
        state[_ALGO_STATE_KEY] = {
            "counters": dict(self._counters),
            "replay": (
                self.replay_buffer.get_state() if self.config.store_replay_in_checkpoint else None
            ),
        }
        return state

    def set_state(self, state: dict) -> None:
        super().set_state(state)
        extra = state.get(_ALGO_STATE_KEY)
        if extra is None:
            return
        # Checkpoints written before a counter existed restore it as 0.
        self._counters = {k: int(extra["counters"].get(k, 0)) for k in _COUNTER_KEYS}
        if extra["replay"] is not None:
            self.replay_buffer.set_state(extra["replay"])
            self._refill_rows = 0
        elif self._counters["prefill_env_steps"] > 0:
            # Without a stored replay the buffer is refilled with random actions before updates
            # resume; those steps count as prefill, so they owe no updates.
            self._refill_rows = min(self.config.prefill_steps, self.config.replay_capacity)


def flatten_batch(sample: dict) -> dict[str, np.ndarray]:
    """Flattens a replay sample's Dict observation into ``obs/<key>`` columns for RLlib."""
    flat = {k: v for k, v in sample.items() if k != "obs"}
    if isinstance(sample["obs"], dict):
        for key, value in sample["obs"].items():
            flat[f"obs/{key}"] = value
    else:
        flat["obs"] = sample["obs"]
    return flat
