"""Exact resume: train → save → restore → train equals an uninterrupted run, step by step.

Slow tier (starts Ray). PPO and nano DreamerV2 on PathFollowing-v0 (dense observation), sampled in
the trial's process (``num_env_runners=0``), PPO with two remote env runners and DreamerV2 with
one (the sweeps' algorithm classes, which checkpoint remote runners' envs). The checkpoint
is taken mid-episode. Every sampled chunk is reduced to digests of its observations, actions and
rewards (and of each env's RNG), and the two continuations must agree on these and on every loss
of every iteration; without the exact state the env trajectories differ.
"""

from __future__ import annotations

import math
import sys

import numpy as np
import pytest
import ray
import torch
import tree
from ray.rllib.algorithms.algorithm import Algorithm
from ray.rllib.algorithms.ppo import PPOConfig
from ray.rllib.callbacks.callbacks import RLlibCallback
from ray.rllib.core.rl_module.default_model_config import DefaultModelConfig

from auv_ray.algorithms.dreamerv2 import DreamerV2Config
from auv_ray.experiments.environments import register_experiment_env
from auv_ray.experiments.exact_resume import (
    EXACT_STATE_KEY,
    REMOTE_RUNNERS_KEY,
    ExactResumeEnvRunner,
    ExactResumePPOLearner,
)
from auv_ray.experiments.trial_algorithms import PPO
from auv_ray.experiments.trial_algorithms import DreamerV2 as TrialDreamerV2

pytestmark = pytest.mark.slow

ENV = "auv_ray/PathFollowing-v0"
ENV_CONFIG = {"observation": {"image": False}, "max_episode_steps": 300}  # Dict(dense)
PPO_ENV_CONFIG = {"observation": {"image": False, "vector": True}, "max_episode_steps": 300}
DIGESTS = ("digest_obs", "digest_actions", "digest_rewards")
ITERATIONS_BEFORE, ITERATIONS_AFTER = 2, 2


def _weighted_sum(data) -> float:
    """Sum over every array of ``data`` (arrays or dicts of them, time first), weighted by t."""
    total = 0.0
    for leaf in tree.flatten(data):
        values = np.asarray(leaf, np.float64)
        steps = np.arange(1, len(values) + 1, dtype=np.float64)
        total += float((steps.reshape(-1, *[1] * (values.ndim - 1)) * values).sum())
    return total


class TrajectoryDigest(RLlibCallback):
    """Logs, per iteration, weighted sums of everything the env runner sampled."""

    def on_sample_end(self, *, env_runner=None, metrics_logger=None, samples=None, **kwargs):
        for episode in samples:
            episode = episode.to_numpy() if not episode.is_numpy else episode
            for name, data in (
                ("digest_obs", episode.get_observations()),
                ("digest_actions", episode.get_actions()),
                ("digest_rewards", episode.get_rewards()),
            ):
                metrics_logger.log_value(name, _weighted_sum(data), reduce="sum")


@pytest.fixture(scope="module", autouse=True)
def ray_session():
    torch.set_num_threads(1)
    # Remote env runners cannot import this test module: ship its callback class by value.
    ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])
    ray.init(num_cpus=2, include_dashboard=False)
    register_experiment_env(ENV)
    yield
    ray.shutdown()


def _common(config, env_config=ENV_CONFIG):
    return (
        config.environment(ENV, env_config=env_config)
        .env_runners(
            num_env_runners=0, num_envs_per_env_runner=1, env_runner_cls=ExactResumeEnvRunner
        )
        .callbacks(TrajectoryDigest)
        .debugging(seed=3)
    )


def ppo_config():
    return _common(
        PPOConfig(algo_class=PPO)
        .training(
            train_batch_size_per_learner=128,
            minibatch_size=32,
            num_epochs=2,
            lr=3e-4,
            learner_class=ExactResumePPOLearner,  # RLlib's PPO learner forgets its KL coefficient
        )
        .rl_module(model_config=DefaultModelConfig(fcnet_hiddens=[16, 16])),
        PPO_ENV_CONFIG,
    )


def dreamer_config():
    return _common(
        DreamerV2Config()
        .env_runners(rollout_fragment_length=8)
        .training(
            model_size="nano",
            batch_size_B=4,
            batch_length_L=8,
            horizon_H=5,
            prefill_steps=48,
            training_ratio=16.0,
            replay_capacity=5000,
            store_replay_in_checkpoint=True,
        )
        .reporting(min_sample_timesteps_per_iteration=40)
    )


def _flat(tree: dict, prefix: str = "") -> dict[str, float]:
    out = {}
    for key, value in tree.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(_flat(value, name + "/"))
        elif isinstance(value, (int, float, np.floating, np.integer)):
            out[name] = float(value)
    return out


def _comparable(result: dict) -> dict[str, float]:
    """Losses and sampling digests of one iteration (timings left out)."""
    flat = _flat(result)
    keys = [k for k in flat if k.startswith("learners/") and "loss" in k]
    keys += [f"env_runners/{d}" for d in DIGESTS]
    keys += ["num_env_steps_sampled_lifetime"]
    return {k: flat[k] for k in keys if k in flat}


def _continuations(config, tmp_path):
    algo = config.build_algo()
    try:
        for _ in range(ITERATIONS_BEFORE):
            algo.train()
        group = algo.env_runner_group  # the remote runners sample when there are any
        done = group.foreach_env_runner(
            lambda r: r._ongoing_episodes[0].is_done,
            local_env_runner=group.num_remote_env_runners() == 0,
        )
        assert done and not any(done), "checkpoint not mid-episode"
        path = algo.save_to_path(str(tmp_path / "checkpoint"))
        straight = [_comparable(algo.train()) for _ in range(ITERATIONS_AFTER)]
    finally:
        algo.stop()
    restored = Algorithm.from_checkpoint(path)
    try:
        resumed = [_comparable(restored.train()) for _ in range(ITERATIONS_AFTER)]
    finally:
        restored.stop()
    return path, straight, resumed


def _assert_identical(straight, resumed):
    for i, (a, b) in enumerate(zip(straight, resumed, strict=True)):
        assert [k for k in a if k.startswith("learners/")], "no loss reported"
        assert a.keys() == b.keys()
        differ = {
            k: (a[k], b[k])
            for k in a
            if not (a[k] == b[k] or (math.isnan(a[k]) and math.isnan(b[k])))
        }
        assert not differ, f"iteration {ITERATIONS_BEFORE + i + 1} differs: {differ}"


def _one_iteration_without(path, config, strip) -> dict[str, float]:
    """The control: one iteration of ``config``'s algorithm given the checkpoint's state at
    ``path`` after ``strip(state)`` removed the saved envs and generators from it."""
    loaded = Algorithm.from_checkpoint(path)
    try:
        state = loaded.get_state()
    finally:
        loaded.stop()
    strip(state)
    fresh = config.build_algo()
    try:
        fresh.set_state(state)
        return _comparable(fresh.train())
    finally:
        fresh.stop()


def _strip_remote_runners(expected: list[int]):
    def strip(state: dict) -> None:
        assert sorted(state.pop(REMOTE_RUNNERS_KEY)["runners"]) == expected

    return strip


def test_ppo_resumes_exactly_and_would_not_without_the_exact_state(tmp_path):
    path, straight, resumed = _continuations(ppo_config(), tmp_path)
    _assert_identical(straight, resumed)
    # The control: the same checkpoint without the envs and generators resumes differently.
    diverged = _one_iteration_without(
        path, ppo_config(), lambda state: state["env_runner"].pop(EXACT_STATE_KEY)
    )
    assert diverged["env_runners/digest_obs"] != straight[0]["env_runners/digest_obs"]


def test_ppo_with_remote_env_runners_resumes_exactly(tmp_path):
    """Two remote env runners (PPO at ``full``): their envs and generators are in the checkpoint."""
    config = ppo_config().env_runners(num_env_runners=2)
    path, straight, resumed = _continuations(config, tmp_path)
    _assert_identical(straight, resumed)
    diverged = _one_iteration_without(path, config, _strip_remote_runners([1, 2]))
    assert diverged["env_runners/digest_obs"] != straight[0]["env_runners/digest_obs"]


def test_dreamerv2_resumes_exactly(tmp_path):
    _, straight, resumed = _continuations(dreamer_config(), tmp_path)
    _assert_identical(straight, resumed)


def test_dreamerv2_with_a_remote_env_runner_resumes_exactly(tmp_path):
    """One remote env runner: its env, generators and acting state come back from the checkpoint."""
    config = dreamer_config().env_runners(num_env_runners=1)
    config.algo_class = TrialDreamerV2
    path, straight, resumed = _continuations(config, tmp_path)
    _assert_identical(straight, resumed)
    diverged = _one_iteration_without(path, config, _strip_remote_runners([1]))
    assert diverged["env_runners/digest_obs"] != straight[0]["env_runners/digest_obs"]
