"""DreamerV2 end to end on RLlib: train iterations, several env runners, checkpoints, inference.

Slow tier (starts Ray). Nano model, B=4, L=8, H=5, prefill 64 steps, training ratio 16.
"""

import math

import gymnasium as gym
import numpy as np
import pytest
import ray
import torch
from ray.rllib.algorithms.algorithm import Algorithm
from ray.rllib.core import (
    COMPONENT_LEARNER,
    COMPONENT_LEARNER_GROUP,
    COMPONENT_RL_MODULE,
    DEFAULT_MODULE_ID,
)
from ray.rllib.core.columns import Columns
from ray.rllib.core.rl_module.rl_module import RLModule
from ray.tune import register_env

import auv_ray.envs  # noqa: F401  (registers the auv_ray/* Gymnasium ids)
from auv_ray.algorithms.dreamerv2 import DreamerV2, DreamerV2TorchRLModule

from ._nano_config import NANO_B, NANO_FRAGMENT, NANO_H, NANO_L, NANO_TRAINING, build_nano_config

pytestmark = pytest.mark.slow

B, L, H, FRAGMENT = NANO_B, NANO_L, NANO_H, NANO_FRAGMENT
PREFILL, RATIO = NANO_TRAINING["prefill_steps"], NANO_TRAINING["training_ratio"]
PATH_FOLLOWING = "auv_ray/PathFollowing-v0"


def _make_path_following(env_config):
    return gym.make(PATH_FOLLOWING, config=dict(env_config))


@pytest.fixture(scope="module", autouse=True)
def ray_session():
    torch.set_num_threads(1)
    ray.init(num_cpus=2, include_dashboard=False)
    register_env(PATH_FOLLOWING, _make_path_following)
    yield
    ray.shutdown()


def tiny_config(env, env_config=None, **training):
    # The default 1e6 image rows (12 GB) exceed small machines.
    return build_nano_config(env, env_config, **{"replay_capacity": 20_000, **training})


def learner_model(algo):
    return algo.learner_group._learner.module[DEFAULT_MODULE_ID].unwrapped().model


def check_result(result, replay_holds_everything=True):
    learner = result["learners"][DEFAULT_MODULE_ID]
    for key in (
        "wm/loss",
        "wm/kl",
        "wm/reward_loss",
        "wm/continue_loss",
        "actor/loss",
        "critic/loss",
        "actor/entropy",
        "imagined/return_mean",
        "world_model_grad_norm",
        "actor_grad_norm",
        "critic_grad_norm",
        "num_updates_applied",
        "num_nonfinite_skipped",
    ):
        assert key in learner, key
        assert math.isfinite(float(learner[key])), (key, learner[key])
    assert learner["num_nonfinite_skipped"] == 0
    prefill, regular = result["num_env_steps_prefill"], result["num_env_steps_regular"]
    assert prefill >= PREFILL
    assert result["num_env_steps_total"] == prefill + regular
    updates = result["num_updates_lifetime"]
    pretrain = result["num_pretrain_updates"]
    assert pretrain == 1  # the official `pretrain: 1` burst after prefill
    assert updates == math.floor(RATIO * regular / (B * L) + 1e-9) + pretrain
    assert result["num_replayed_steps_lifetime"] == updates * B * L
    assert result["actual_training_ratio"] == pytest.approx(updates * B * L / regular)
    if replay_holds_everything:
        assert result["replay_num_rows"] >= prefill + regular  # + one reset row per episode
    assert learner["num_updates_applied"] == updates


@pytest.mark.parametrize(
    ("env", "env_config"),
    [
        ("Pendulum-v1", None),
        ("CartPole-v1", None),
        (PATH_FOLLOWING, {}),  # Dict(dense, image): CNN + MLP encoders
    ],
)
def test_three_iterations_train_with_finite_metrics(env, env_config):
    algo = tiny_config(env, env_config).build_algo()
    try:
        results = [algo.train() for _ in range(3)]
        for result in results:
            check_result(result)
        assert results[-1]["num_updates_lifetime"] > results[0]["num_updates_lifetime"] > 0
        assert algo.replay_buffer is not None and algo.local_replay_buffer is None
    finally:
        algo.stop()


def test_two_env_runners_with_two_envs_each():
    config = tiny_config("CartPole-v1").env_runners(
        num_env_runners=2, num_envs_per_env_runner=2, rollout_fragment_length=4
    )
    algo = config.build_algo()
    try:
        for _ in range(2):
            result = algo.train()
        check_result(result)
        assert result["env_runners"]["num_episodes_lifetime"] > 0
        # Weights reached the remote runners after the updates.
        learner_state = algo.learner_group.get_weights()[DEFAULT_MODULE_ID]
        remote = algo.env_runner_group.foreach_env_runner(
            lambda runner: runner.module.get_state(inference_only=True), local_env_runner=False
        )
        assert len(remote) == 2
        key = next(k for k in learner_state if k.startswith("model.actor."))
        for state in remote:
            np.testing.assert_allclose(state[key], learner_state[key])
    finally:
        algo.stop()


def _state_equal(a, b):
    assert a.keys() == b.keys()
    for key in a:
        torch.testing.assert_close(torch.as_tensor(a[key]), torch.as_tensor(b[key]))


def test_checkpoint_round_trip_restores_training_exactly(tmp_path):
    config = tiny_config("Pendulum-v1", store_replay_in_checkpoint=True, slow_critic_update=3)
    algo = config.build_algo()
    try:
        for _ in range(2):
            before = algo.train()
        path = algo.save_to_path(str(tmp_path / "ckpt"))
        model = learner_model(algo)
        weights = {k: v.clone() for k, v in model.state_dict().items()}
        optim_state = algo.learner_group._learner._get_optimizer_state()
        learner_counters = dict(algo.learner_group._learner._counters)
        replay, replay_rows = algo.replay_buffer, algo.replay_buffer.get_num_timesteps()
        counters = dict(algo._counters)
    finally:
        algo.stop()

    restored = Algorithm.from_checkpoint(path)
    try:
        assert isinstance(restored, DreamerV2)
        assert restored.iteration == 2
        _state_equal(weights, learner_model(restored).state_dict())
        learner = restored.learner_group._learner
        assert learner._counters == learner_counters
        assert learner_counters["num_slow_critic_copies"] >= 2
        restored_optim = learner._get_optimizer_state()
        assert restored_optim.keys() == optim_state.keys()
        for name, state in optim_state.items():
            adam_state = state["state"]["state"]
            assert adam_state, name  # Adam moments exist after the updates
            for param_id, param_state in adam_state.items():
                _state_equal(param_state, restored_optim[name]["state"]["state"][param_id])
        assert restored._counters == counters
        assert restored.replay_buffer.get_num_timesteps() == replay_rows
        # Same stored rows and same sampling generator state: identical windows.
        mine, theirs = replay.sample(B, L), restored.replay_buffer.sample(B, L)
        for key in mine:
            np.testing.assert_array_equal(mine[key], theirs[key])
        # The sampling streams continue where they stopped.
        torch.testing.assert_close(
            learner_model(restored).get_rng_state()["cpu"], model.get_rng_state()["cpu"]
        )

        after = restored.train()
        check_result(after)
        new_regular = after["num_env_steps_regular"] - before["num_env_steps_regular"]
        new_updates = after["num_updates_lifetime"] - before["num_updates_lifetime"]
        # No catch-up burst: only the updates owed for the new env steps.
        assert new_updates <= math.ceil(RATIO * new_regular / (B * L))
        assert after["num_env_steps_prefill"] == before["num_env_steps_prefill"]  # no new prefill
    finally:
        restored.stop()


def test_restore_without_replay_refills_before_training(tmp_path):
    algo = tiny_config("Pendulum-v1").build_algo()
    try:
        before = algo.train()
        path = algo.save_to_path(str(tmp_path / "ckpt"))
    finally:
        algo.stop()
    restored = Algorithm.from_checkpoint(path)
    try:
        after = restored.train()
        check_result(after, replay_holds_everything=False)
        assert after["num_env_steps_prefill"] >= before["num_env_steps_prefill"] + PREFILL
        assert after["num_updates_lifetime"] >= before["num_updates_lifetime"]
    finally:
        restored.stop()


def test_rl_module_alone_loads_from_checkpoint_and_acts_statefully(tmp_path):
    algo = tiny_config(PATH_FOLLOWING, {}).build_algo()
    try:
        algo.train()
        path = algo.save_to_path(str(tmp_path / "ckpt"))
        trained_actor = {k: v.clone() for k, v in learner_model(algo).actor.state_dict().items()}
    finally:
        algo.stop()

    module = RLModule.from_checkpoint(
        f"{path}/{COMPONENT_LEARNER_GROUP}/{COMPONENT_LEARNER}/{COMPONENT_RL_MODULE}/{DEFAULT_MODULE_ID}"
    )
    assert isinstance(module, DreamerV2TorchRLModule)
    _state_equal(trained_actor, module.model.actor.state_dict())

    env = gym.make(PATH_FOLLOWING)
    obs, _ = env.reset(seed=0)
    initial = module.get_initial_state()
    state = {k: v.unsqueeze(0) for k, v in initial.items()}
    is_first = torch.ones(1)
    hs = []
    for _ in range(4):
        batch_obs = {k: torch.as_tensor(v).unsqueeze(0) for k, v in obs.items()}
        out = module.forward_inference(
            {Columns.OBS: batch_obs, Columns.STATE_IN: state, "is_first": is_first}
        )
        action = out[Columns.ACTIONS][0].numpy()
        assert action.shape == (2,) and np.all(np.abs(action) <= 1.0)
        state, is_first = out[Columns.STATE_OUT], torch.zeros(1)
        assert state["h"].shape == (1, *initial["h"].shape)
        hs.append(state["h"].clone())
        obs, *_ = env.step(action)
    assert not torch.allclose(hs[0], hs[-1])  # the recurrent state carries information

    # is_first resets a carried state: h after the step equals the one from the initial state.
    batch_obs = {k: torch.as_tensor(v).unsqueeze(0) for k, v in obs.items()}
    fresh = {k: v.unsqueeze(0) for k, v in initial.items()}
    from_fresh = module.forward_inference(
        {Columns.OBS: batch_obs, Columns.STATE_IN: fresh, "is_first": torch.ones(1)}
    )
    from_reset = module.forward_inference(
        {Columns.OBS: batch_obs, Columns.STATE_IN: state, "is_first": torch.ones(1)}
    )
    carried = module.forward_inference(
        {Columns.OBS: batch_obs, Columns.STATE_IN: state, "is_first": torch.zeros(1)}
    )
    torch.testing.assert_close(
        from_fresh[Columns.STATE_OUT]["h"], from_reset[Columns.STATE_OUT]["h"]
    )
    assert not torch.allclose(carried[Columns.STATE_OUT]["h"], from_fresh[Columns.STATE_OUT]["h"])


def test_same_seed_same_training():
    def run(seed):
        algo = tiny_config("Pendulum-v1").debugging(seed=seed).build_algo()
        try:
            algo.train()
            algo.train()
            weights = {k: v.clone() for k, v in learner_model(algo).state_dict().items()}
            return weights, algo.replay_buffer.sample(B, L)
        finally:
            algo.stop()

    (weights_a, replay_a), (weights_b, replay_b) = run(0), run(0)
    _state_equal(weights_a, weights_b)
    for key in replay_a:
        np.testing.assert_array_equal(replay_a[key], replay_b[key])
    weights_c, _ = run(1)
    assert any(not torch.equal(weights_a[k], weights_c[k]) for k in weights_a)
