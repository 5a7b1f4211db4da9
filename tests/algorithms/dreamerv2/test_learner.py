"""DreamerV2TorchLearner without Ray: own optimisers, finite checks, weight decay, slow critic."""

import gymnasium as gym
import numpy as np
import pytest
import torch
from ray.rllib.core import DEFAULT_MODULE_ID
from ray.rllib.policy.sample_batch import SampleBatch
from ray.rllib.utils.metrics import NUM_ENV_STEPS_SAMPLED_LIFETIME

from auv_ray.algorithms.dreamerv2 import DreamerV2Config
from auv_ray.algorithms.dreamerv2 import dreamerv2_learner as learner_module
from auv_ray.algorithms.dreamerv2.dreamerv2 import flatten_batch
from auv_ray.algorithms.dreamerv2.dreamerv2_learner import OPTIMIZER_NAMES

B, L = 2, 4
OBS_SPACE = gym.spaces.Box(-1.0, 1.0, (3,), np.float32)
ACT_SPACE = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)


def make_learner(**training):
    torch.set_num_threads(1)
    settings = {
        "model_size": "nano",
        "batch_size_B": B,
        "batch_length_L": L,
        "horizon_H": 3,
        "prefill_steps": B * L,
    }
    settings.update(training)
    config = (
        DreamerV2Config()
        .environment(observation_space=OBS_SPACE, action_space=ACT_SPACE)
        .training(**settings)
        .debugging(seed=0)
    )
    return config.build_learner()


def make_batch(seed=0, reward_value=None):
    rng = np.random.default_rng(seed)
    is_first = np.zeros((B, L), np.float32)
    is_first[:, 0] = 1.0
    rewards = rng.normal(size=(B, L)).astype(np.float32)
    if reward_value is not None:
        rewards[:] = reward_value
    sample = {
        "obs": rng.uniform(-1, 1, (B, L, 3)).astype(np.float32),
        "prev_actions": rng.uniform(-1, 1, (B, L, 1)).astype(np.float32),
        "rewards": rewards,
        "is_first": is_first,
        "is_terminated": np.zeros((B, L), np.float32),
    }
    return SampleBatch(flatten_batch(sample)).as_multi_agent()


def update(learner, batch):
    return learner.update(batch=batch, timesteps={NUM_ENV_STEPS_SAMPLED_LIFETIME: 0})


def model_of(learner):
    return learner.module[DEFAULT_MODULE_ID].unwrapped().model


def snapshot(module):
    return {k: v.detach().clone() for k, v in module.state_dict().items()}


def test_three_adam_optimisers_over_disjoint_parameter_sets():
    learner = make_learner()
    model = model_of(learner)
    optimizers = dict(learner.get_optimizers_for_module(DEFAULT_MODULE_ID))
    assert tuple(optimizers) == OPTIMIZER_NAMES
    for name, optim in optimizers.items():
        assert isinstance(optim, torch.optim.Adam)
        assert optim.param_groups[0]["eps"] == 1e-5
        assert optim.param_groups[0]["fused"]  # one kernel per parameter
        params = {id(p) for g in optim.param_groups for p in g["params"]}
        assert params == {id(p) for p in getattr(model, name).parameters()}
    slow = {id(p) for p in model.slow_critic.parameters()}
    assert not slow & {
        id(p) for o in optimizers.values() for g in o.param_groups for p in g["params"]
    }


@pytest.mark.parametrize("keep", [True, False])
def test_build_keeps_freed_memory_as_configured(monkeypatch, keep):
    calls = []
    monkeypatch.setattr(learner_module, "keep_freed_memory", lambda: calls.append(1) or True)
    make_learner(keep_freed_memory=keep)
    assert len(calls) == (1 if keep else 0)


def test_each_optimiser_gets_the_gradient_of_its_own_loss_only():
    learner = make_learner()
    model = model_of(learner)
    sample = make_batch().policy_batches[DEFAULT_MODULE_ID]
    batch = {DEFAULT_MODULE_ID: {k: torch.as_tensor(sample[k]) for k in sample.keys()}}
    fwd_out = learner.module.forward_train(batch)
    losses = fwd_out[DEFAULT_MODULE_ID]["losses"]
    expected = {}
    for name in OPTIMIZER_NAMES:
        params = list(getattr(model, name).parameters())
        grads = torch.autograd.grad(losses[name], params, retain_graph=True, allow_unused=True)
        expected[name] = [
            torch.zeros_like(p) if g is None else g for p, g in zip(params, grads, strict=True)
        ]
    loss_per_module = learner.compute_losses(fwd_out=fwd_out, batch=batch)
    grads = learner.compute_gradients(loss_per_module)
    for name in OPTIMIZER_NAMES:
        for param, want in zip(getattr(model, name).parameters(), expected[name], strict=True):
            torch.testing.assert_close(grads[learner.get_param_ref(param)], want)
    # The actor's dynamics gradient flows through the world model but must not update it:
    # the world-model gradient equals that of the world-model loss alone (checked above), and
    # the actor loss does reach the actor.
    assert any(g.abs().sum() > 0 for g in expected["actor"])


def test_non_finite_update_is_skipped_counted_and_eventually_raises():
    learner = make_learner(max_consecutive_nonfinite=2)
    model = model_of(learner)
    before = snapshot(model)
    for skipped in (1, 2):
        update(learner, make_batch(reward_value=np.nan))
        after = snapshot(model)
        for key in ("world_model", "actor", "critic"):
            for name in before:
                if name.startswith(key + "."):
                    torch.testing.assert_close(after[name], before[name])
        assert learner._counters["num_nonfinite_skipped"] == skipped
    update(learner, make_batch())  # a finite update resets the run of skipped ones
    assert learner._counters["consecutive_nonfinite"] == 0
    assert learner._counters["num_updates_applied"] == 1
    for _ in range(2):
        update(learner, make_batch(reward_value=np.nan))
    with pytest.raises(RuntimeError, match="max_consecutive_nonfinite=2"):
        update(learner, make_batch(reward_value=np.nan))


def test_decoupled_weight_decay_is_not_scaled_by_the_learning_rate():
    learner = make_learner(weight_decay=0.5, world_model_lr=1e-12, actor_lr=1e-12, critic_lr=1e-12)
    model = model_of(learner)
    before = snapshot(model.critic)
    update(learner, make_batch())
    after = snapshot(model.critic)
    for name, value in before.items():
        torch.testing.assert_close(after[name], 0.5 * value, atol=1e-9, rtol=1e-6)


def test_slow_critic_is_a_hard_copy_every_n_updates_and_its_counter_checkpoints():
    learner = make_learner(slow_critic_update=2)
    model = model_of(learner)
    initial_critic = snapshot(model.critic)
    update(learner, make_batch(0))
    torch.testing.assert_close(snapshot(model.slow_critic), initial_critic)  # copied at update 0
    update(learner, make_batch(1))
    critic_after_two = snapshot(model.critic)
    assert any(not torch.equal(critic_after_two[k], initial_critic[k]) for k in initial_critic)
    torch.testing.assert_close(snapshot(model.slow_critic), initial_critic)  # not yet
    update(learner, make_batch(2))
    torch.testing.assert_close(snapshot(model.slow_critic), critic_after_two)  # copy before #3
    assert learner._counters["num_slow_critic_copies"] == 2

    state = learner.get_state()
    other = make_learner(slow_critic_update=2)
    other.set_state(state)
    assert other._counters == learner._counters
    torch.testing.assert_close(snapshot(model_of(other).slow_critic), critic_after_two)
