"""DreamerV2Model: losses on several spaces, gradient isolation, acting, imagination."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch

from auv_ray.algorithms.dreamerv2.dreamer_model import DreamerV2Model

from ._model_inputs import (
    BOX_ACTIONS,
    DISCRETE_ACTIONS,
    IMAGE_DENSE_SPACE,
    VECTOR_SPACE,
    random_batch,
    random_obs,
    slice_obs,
)

HYPER = {"horizon": 5}
SPACES = {
    "box": (VECTOR_SPACE, BOX_ACTIONS),
    "discrete": (VECTOR_SPACE, DISCRETE_ACTIONS),
    "dict_image_dense": (IMAGE_DENSE_SPACE, BOX_ACTIONS),
}


def make_model(obs_space=VECTOR_SPACE, action_space=BOX_ACTIONS, **overrides):
    return DreamerV2Model(obs_space, action_space, {"model_size": "nano", "seed": 0, **overrides})


def _grad_norms(model):
    parts = {"world_model": model.world_model, "actor": model.actor, "critic": model.critic}
    return {
        name: sum(float(p.grad.abs().sum()) for p in module.parameters() if p.grad is not None)
        for name, module in parts.items()
    }


@pytest.mark.parametrize("name", sorted(SPACES))
def test_compute_losses_finite_with_isolated_gradients(name):
    obs_space, action_space = SPACES[name]
    model = make_model(obs_space, action_space)
    batch = random_batch(obs_space, action_space, 3, 6)
    losses, metrics = model.compute_losses(batch, HYPER)
    assert set(losses) == {"world_model", "actor", "critic"}
    for value in [*losses.values(), *metrics.values()]:
        assert value.dim() == 0 and torch.isfinite(value)
    keys = ["obs"] if name != "dict_image_dense" else ["dense", "image"]
    for key in [f"wm/loss_{k}" for k in keys] + [
        "wm/kl",
        "wm/prior_entropy",
        "wm/posterior_entropy",
        "wm/reward_loss",
        "wm/continue_loss",
        "actor/loss",
        "actor/entropy",
        "critic/loss",
        "imagined/return_mean",
        "imagined/value_mean",
    ]:
        assert key in metrics, key
    owners = {"world_model": "world_model", "actor": "actor", "critic": "critic"}
    for loss_name, owner in owners.items():
        model.zero_grad(set_to_none=True)
        losses[loss_name].backward(retain_graph=True)
        norms = _grad_norms(model)
        assert norms[owner] > 0, loss_name
        assert all(v == 0 for k, v in norms.items() if k != owner), (loss_name, norms)
        assert all(p.grad is None for p in model.slow_critic.parameters())


def _actor_grad(model, batch, actor_grad, detach_actions):
    """Gradient norm of the actor loss w.r.t. the actor, optionally cutting img_step's action."""
    rssm = model.world_model.rssm
    original = rssm.img_step
    if detach_actions:
        rssm.img_step = lambda state, action, *a, **k: original(state, action.detach(), *a, **k)
    try:
        model.set_rng_state({"cpu": torch.Generator().manual_seed(3).get_state()})
        losses, _ = model.compute_losses(
            batch, {"horizon": 5, "actor_grad": actor_grad, "actor_entropy": 0.0}
        )
        grads = torch.autograd.grad(losses["actor"], list(model.actor.parameters()))
    finally:
        rssm.img_step = original
    return torch.cat([g.flatten() for g in grads])


def test_dynamics_gradient_flows_through_img_step_and_reinforce_needs_none():
    model = make_model()
    batch = random_batch(VECTOR_SPACE, BOX_ACTIONS, 2, 4)
    dynamics = _actor_grad(model, batch, "dynamics", detach_actions=False)
    assert dynamics.abs().sum() > 0
    # With entropy off, the only path from the actor to the dynamics objective is img_step's action.
    cut = _actor_grad(model, batch, "dynamics", detach_actions=True)
    assert cut.abs().sum() == 0
    reinforce = _actor_grad(model, batch, "reinforce", detach_actions=False)
    reinforce_cut = _actor_grad(model, batch, "reinforce", detach_actions=True)
    assert reinforce.abs().sum() > 0
    torch.testing.assert_close(reinforce, reinforce_cut)


def test_terminated_start_states_zero_all_later_imagined_weights():
    model = make_model()
    batch = random_batch(VECTOR_SPACE, BOX_ACTIONS, 2, 4)
    horizon = 5
    batch["is_terminated"][:] = 1.0
    _, metrics = model.compute_losses(batch, {"horizon": horizon})
    # Weights are [1, 0, ..., 0] for every start: their mean over H + 1 steps is 1 / (H + 1).
    torch.testing.assert_close(metrics["imagined/weight_mean"], torch.tensor(1.0 / (horizon + 1)))
    batch["is_terminated"][:] = 0.0
    _, metrics = model.compute_losses(batch, {"horizon": horizon})
    assert metrics["imagined/weight_mean"] > 1.0 / (horizon + 1) + 0.05


def test_continue_head_target_uses_terminated_not_truncated():
    model = make_model()
    batch = random_batch(VECTOR_SPACE, BOX_ACTIONS, 2, 4)
    gamma = 0.9
    with torch.no_grad():
        features = model.world_model.observe(
            {"obs": batch["obs"]},
            batch["prev_actions"],
            batch["is_first"],
            generator=model.generator("cpu"),
        )["features"]
        logits = model.world_model.continue_head(features)
    terminated = torch.zeros(2, 4)
    terminated[0, -1] = 1.0
    batch["is_terminated"] = terminated
    model.set_rng_state({"cpu": torch.Generator().manual_seed(0).get_state()})
    _, metrics = model.compute_losses(batch, {"horizon": 3, "gamma": gamma})
    target = gamma * (1 - terminated)
    want = torch.nn.functional.binary_cross_entropy_with_logits(logits, target)
    torch.testing.assert_close(metrics["wm/continue_loss"], want)


def test_world_model_loss_decreases_on_a_fixed_batch():
    model = make_model(IMAGE_DENSE_SPACE, BOX_ACTIONS)
    batch = random_batch(IMAGE_DENSE_SPACE, BOX_ACTIONS, 2, 5)
    # Uniform-noise pixels cannot be predicted; one random colour per frame can.
    colours = torch.randint(0, 256, (2, 5, 1, 1, 3), generator=torch.Generator().manual_seed(4))
    batch["obs"]["image"] = colours.expand(2, 5, 64, 64, 3).to(torch.uint8).contiguous()
    optimizer = torch.optim.Adam(model.world_model.parameters(), lr=1e-2, eps=1e-5)
    fixed_rng = {"cpu": torch.Generator().manual_seed(9).get_state()}

    def wm_loss():
        model.set_rng_state(fixed_rng)
        return model.compute_losses(batch, HYPER)[0]["world_model"]

    first = float(wm_loss().detach())
    for _ in range(6):
        optimizer.zero_grad()
        wm_loss().backward()
        optimizer.step()
    assert float(wm_loss().detach()) < 0.85 * first


@pytest.mark.parametrize("precision", ["float32", "bfloat16"])
def test_world_model_loss_alone_equals_the_world_model_part_of_all_losses(precision):
    model = make_model(IMAGE_DENSE_SPACE, BOX_ACTIONS)
    batch = random_batch(IMAGE_DENSE_SPACE, BOX_ACTIONS, 2, 5)
    config = {**HYPER, "precision": precision, "kl_scale": 0.3}
    rng = model.get_rng_state()
    losses, metrics = model.compute_losses(batch, config)
    model.set_rng_state(rng)
    alone, alone_metrics = model.world_model_loss(batch, config)
    assert torch.equal(alone, losses["world_model"])
    assert alone_metrics.keys() == {k for k in metrics if k.startswith("wm/")}
    assert not any(value.requires_grad for value in alone_metrics.values())
    alone.backward()
    assert all(p.grad is None for p in [*model.actor.parameters(), *model.critic.parameters()])


def test_same_seed_same_losses_and_other_seed_differs():
    batch = random_batch(VECTOR_SPACE, BOX_ACTIONS, 2, 4)
    a = make_model().compute_losses(batch, HYPER)[1]
    b = make_model().compute_losses(batch, HYPER)[1]
    c = make_model(seed=1).compute_losses(batch, HYPER)[1]
    assert all(torch.equal(a[k], b[k]) for k in a)
    assert not torch.equal(a["wm/loss"], c["wm/loss"])


@pytest.mark.parametrize("name", sorted(SPACES))
def test_act_shapes_bounds_and_reset(name):
    obs_space, action_space = SPACES[name]
    model = make_model(obs_space, action_space)
    gen = torch.Generator().manual_seed(0)
    batch = 4
    obs = random_obs(obs_space, (batch,), gen)
    state = model.initial_state(batch)
    assert state["h"].shape == (batch, model.size.deter)
    assert state["z"].shape == (batch, model.size.stoch * model.size.classes)
    assert state["a"].shape == (batch, model.action_dim)
    actions, state = model.act(obs, state, torch.ones(batch), explore=True)
    if model.is_discrete:
        assert actions.shape == (batch,) and actions.dtype == torch.int64
        torch.testing.assert_close(state["a"].argmax(-1), actions)
    else:
        assert actions.shape == (batch, 2) and actions.abs().max() <= 1.0
        torch.testing.assert_close(state["a"], actions)
    # A row with is_first gives the same result as a fresh zero state (same random draws).
    rng = model.get_rng_state()
    fresh = model.initial_state(batch)
    _, from_reset = model.act(obs, state, torch.ones(batch), explore=False)
    model.set_rng_state(rng)
    _, from_fresh = model.act(obs, fresh, torch.zeros(batch), explore=False)
    torch.testing.assert_close(from_reset["h"], from_fresh["h"])
    model.set_rng_state(rng)
    _, carried = model.act(obs, state, torch.zeros(batch), explore=False)
    assert not torch.allclose(carried["h"], from_fresh["h"])


def test_act_rejects_time_axis_and_bad_is_first():
    model = make_model()
    obs = torch.zeros(2, 3, 5)
    with pytest.raises(ValueError, match="act expects observation"):
        model.act(obs, model.initial_state(2), torch.ones(2), explore=False)
    with pytest.raises(ValueError, match="is_first"):
        model.act(torch.zeros(2, 5), model.initial_state(2), torch.ones(2, 1), explore=False)


def test_imagine_future_shapes_and_dependence_on_future_actions():
    model = make_model(IMAGE_DENSE_SPACE, BOX_ACTIONS)
    context, future = 3, 4
    batch = random_batch(IMAGE_DENSE_SPACE, BOX_ACTIONS, 2, context + future)
    args = (
        slice_obs(batch["obs"], slice(0, context)),
        batch["prev_actions"][:, :context],
        batch["is_first"][:, :context],
    )
    rng = model.get_rng_state()
    out = model.imagine_future(*args, batch["prev_actions"][:, context:])
    total = context + future
    assert out["image"].shape == (2, total, 64, 64, 3) and out["image"].dtype == torch.uint8
    assert out["dense"].shape == (2, total, 7) and out["dense"].dtype == torch.float32
    assert out["reward"].shape == (2, total) and out["continue"].shape == (2, total)
    assert torch.all((out["continue"] >= 0) & (out["continue"] <= 1))
    model.set_rng_state(rng)
    other = batch["prev_actions"][:, context:].clone()
    other[:, 1] = -other[:, 1] + 0.3
    out2 = model.imagine_future(*args, other)
    torch.testing.assert_close(out["dense"][:, : context + 1], out2["dense"][:, : context + 1])
    assert not torch.allclose(out["dense"][:, context + 1], out2["dense"][:, context + 1])


def test_imagine_future_discrete_accepts_integer_actions():
    model = make_model(VECTOR_SPACE, DISCRETE_ACTIONS)
    batch = random_batch(VECTOR_SPACE, DISCRETE_ACTIONS, 2, 5)
    out = model.imagine_future(
        batch["obs"][:, :2],
        batch["prev_actions"][:, :2].argmax(-1),
        batch["is_first"][:, :2],
        torch.tensor([[0, 1, 2], [2, 2, 0]]),
    )
    assert out["obs"].shape == (2, 5, 5)


def test_slow_critic_is_a_frozen_hard_copy():
    model = make_model()
    assert all(not p.requires_grad for p in model.slow_critic.parameters())
    with torch.no_grad():
        for p in model.critic.parameters():
            p.add_(1.0)
    features = torch.randn(3, model.world_model.feature_dim)
    assert not torch.allclose(model.critic(features), model.slow_critic(features))
    model.update_slow_critic()
    torch.testing.assert_close(model.critic(features), model.slow_critic(features))
    assert all(not p.requires_grad for p in model.slow_critic.parameters())


def test_bad_configuration_raises_clear_errors():
    with pytest.raises(ValueError, match="model_size"):
        DreamerV2Model(VECTOR_SPACE, BOX_ACTIONS, {"model_size": "huge"})
    with pytest.raises(ValueError, match="unknown model_config keys"):
        DreamerV2Model(VECTOR_SPACE, BOX_ACTIONS, {"model_size": "nano", "depth": 3})
    with pytest.raises(ValueError, match="deter"):
        DreamerV2Model(VECTOR_SPACE, BOX_ACTIONS, {"model_size": "nano", "deter": 0})
    with pytest.raises(ValueError, match="action space"):
        DreamerV2Model(VECTOR_SPACE, gym.spaces.MultiDiscrete([2, 2]), {"model_size": "nano"})
    with pytest.raises(ValueError, match="only Box"):
        DreamerV2Model(
            gym.spaces.Dict({"x": gym.spaces.Discrete(3)}), BOX_ACTIONS, {"model_size": "nano"}
        )
    model = make_model()
    batch = random_batch(VECTOR_SPACE, BOX_ACTIONS, 2, 4)
    with pytest.raises(ValueError, match="unknown loss hyperparameters"):
        model.compute_losses(batch, {"horizont": 3})
    with pytest.raises(ValueError, match="loss_scales"):
        model.compute_losses(batch, {"loss_scales": {"image": 1.0}})
    flat = {**batch, "obs": batch["obs"][:, 0], "prev_actions": batch["prev_actions"][:, 0]}
    flat.update(
        rewards=batch["rewards"][:, 0],
        is_first=batch["is_first"][:, 0],
        is_terminated=batch["is_terminated"][:, 0],
    )
    with pytest.raises(ValueError, match=r"\[B, L\]"):
        model.compute_losses(flat, HYPER)


def test_parameter_counts_are_pinned():
    """Exact counts for the 64×64×3 image + 7-dense observation and a 2-d Box action."""
    expected = {
        "nano": {
            "encoder": 12316,
            "rssm": 15328,
            "decoder": 65142,
            "reward": 2657,
            "continue": 2657,
            "actor": 2756,
            "critic": 2657,
            "total": 103513,
        },
        "small": {
            "encoder": 214840,
            "rssm": 619312,
            "decoder": 1257666,
            "reward": 131801,
            "continue": 131801,
            "actor": 132404,
            "critic": 131801,
            "total": 2619625,
        },
        "thesis": {
            "encoder": 2035712,
            "rssm": 1326448,
            "decoder": 10860618,
            "reward": 971601,
            "continue": 971601,
            "actor": 972804,
            "critic": 971601,
            "total": 18110385,
        },
    }
    for size, want in expected.items():
        counts = DreamerV2Model(IMAGE_DENSE_SPACE, BOX_ACTIONS, {"model_size": size, "seed": 0})
        got = counts.parameter_counts()
        assert {k: got[k] for k in want} == want, size
        assert got["world_model"] == sum(
            got[k] for k in ("encoder", "rssm", "decoder", "reward", "continue")
        )
    # Thesis Table 6.1: "18 M".
    assert 17.5e6 < expected["thesis"]["total"] < 18.5e6


def test_discrete_vector_nano_parameter_count():
    space = gym.spaces.Box(-np.inf, np.inf, (4,), np.float32)
    counts = DreamerV2Model(
        space, gym.spaces.Discrete(2), {"model_size": "nano"}
    ).parameter_counts()
    assert counts["actor"] == (48 * 32 + 32) + (32 * 32 + 32) + (32 * 2 + 2)


def test_without_continue_head_weights_are_powers_of_gamma():
    model = make_model()
    batch = random_batch(VECTOR_SPACE, BOX_ACTIONS, 2, 4)
    gamma, horizon = 0.9, 4
    _, metrics = model.compute_losses(
        batch, {"horizon": horizon, "gamma": gamma, "pred_continue": False}
    )
    assert "wm/continue_loss" not in metrics
    want = sum(gamma**t for t in range(horizon + 1)) / (horizon + 1)
    torch.testing.assert_close(metrics["imagined/weight_mean"], torch.tensor(want))


@pytest.mark.parametrize("name", ["box", "discrete"])
def test_mixed_actor_gradient_and_exploration_noise(name):
    obs_space, action_space = SPACES[name]
    model = make_model(obs_space, action_space, expl_noise=0.5)
    batch = random_batch(obs_space, action_space, 2, 4)
    losses, _ = model.compute_losses(batch, {"horizon": 4, "actor_grad": "both"})
    grads = torch.autograd.grad(losses["actor"], list(model.actor.parameters()))
    assert all(torch.isfinite(g).all() for g in grads) and any(g.abs().sum() > 0 for g in grads)
    obs = random_obs(obs_space, (64,), torch.Generator().manual_seed(1))
    actions, _ = model.act(obs, model.initial_state(64), torch.ones(64), explore=True)
    if model.is_discrete:
        assert actions.min() >= 0 and actions.max() < action_space.n
    else:
        assert actions.abs().max() <= 1.0
