"""Sequence semantics of the world model: [B, L] scans, resets, time alignment."""

from __future__ import annotations

import pytest
import torch

from auv_ray.algorithms.dreamerv2.dreamer_model import DreamerV2Model

from ._model_inputs import BOX_ACTIONS, IMAGE_DENSE_SPACE, VECTOR_SPACE, random_batch

B, LENGTH = 3, 6


@pytest.fixture(scope="module")
def world_model():
    return DreamerV2Model(VECTOR_SPACE, BOX_ACTIONS, {"model_size": "nano", "seed": 0}).world_model


def _observe(wm, obs, prev_actions, is_first, seed=11):
    return wm.observe(
        {"obs": obs}, prev_actions, is_first, generator=torch.Generator().manual_seed(seed)
    )


def _inputs(seed=0):
    batch = random_batch(VECTOR_SPACE, BOX_ACTIONS, B, LENGTH, seed)
    return batch["obs"].clone(), batch["prev_actions"].clone(), batch["is_first"].clone()


def test_posterior_at_last_step_depends_on_the_first_observation(world_model):
    obs, prev_actions, is_first = _inputs()
    obs.requires_grad_(True)
    out = _observe(world_model, obs, prev_actions, is_first)
    (grad,) = torch.autograd.grad(out["post_logits"][:, -1].sum(), obs)
    assert grad[:, 0].abs().sum() > 0
    # In value, the first observation reaches the last step only through the sampled latents
    # (a changed draw at step 0 changes every h after it), so look over several seeded draws.
    changed = obs.detach().clone()
    changed[:, 0] += 3.0
    differs = [
        not torch.allclose(
            _observe(world_model, obs, prev_actions, is_first, seed)["post_logits"][:, -1],
            _observe(world_model, changed, prev_actions, is_first, seed)["post_logits"][:, -1],
        )
        for seed in range(11, 21)
    ]
    assert any(differs)


def test_is_first_inside_the_window_cuts_the_dependence(world_model):
    obs, prev_actions, is_first = _inputs()
    is_first[:, 1] = 1.0
    prev_actions[:, 1] = 0.0
    changed = obs.clone()
    changed[:, 0] += 3.0
    out = _observe(world_model, obs, prev_actions, is_first)
    out2 = _observe(world_model, changed, prev_actions, is_first)
    assert not torch.equal(out["post_logits"][:, 0], out2["post_logits"][:, 0])
    torch.testing.assert_close(
        out["post_logits"][:, 1:], out2["post_logits"][:, 1:], rtol=0, atol=0
    )
    # The previous action is reset as well: a non-zero prev action at an is_first step is ignored.
    noisy = prev_actions.clone()
    noisy[:, 1] = 0.7
    out3 = _observe(world_model, obs, noisy, is_first)
    torch.testing.assert_close(out["post_logits"], out3["post_logits"], rtol=0, atol=0)


def test_prev_action_at_t_changes_the_prior_at_t_not_before(world_model):
    obs, prev_actions, is_first = _inputs()
    t = 3
    changed = prev_actions.clone()
    changed[:, t] = -changed[:, t] + 0.5
    out = _observe(world_model, obs, prev_actions, is_first)
    out2 = _observe(world_model, obs, changed, is_first)
    torch.testing.assert_close(
        out["prior_logits"][:, :t], out2["prior_logits"][:, :t], rtol=0, atol=0
    )
    assert not torch.allclose(out["prior_logits"][:, t], out2["prior_logits"][:, t])


def test_observe_equals_step_by_step_obs_step(world_model):
    obs, prev_actions, is_first = _inputs()
    is_first[1, 3] = 1.0
    out = _observe(world_model, obs, prev_actions, is_first, seed=5)
    gen = torch.Generator().manual_seed(5)
    state = world_model.initial_state(B)
    for t in range(LENGTH):
        post, prior = world_model.obs_step(
            state, prev_actions[:, t], {"obs": obs[:, t]}, is_first[:, t], generator=gen
        )
        torch.testing.assert_close(out["h"][:, t], post["h"])
        torch.testing.assert_close(out["post_logits"][:, t].flatten(-2), post["logits"])
        torch.testing.assert_close(out["prior_logits"][:, t].flatten(-2), prior["logits"])
        # obs_step also draws a prior sample (observe does not), so continue from observe's draw.
        state = {"h": post["h"], "z": out["z_flat"][:, t]}


def test_observe_output_shapes(world_model):
    obs, prev_actions, is_first = _inputs()
    out = _observe(world_model, obs, prev_actions, is_first)
    rssm = world_model.rssm
    assert out["h"].shape == (B, LENGTH, rssm.deter)
    assert out["z"].shape == (B, LENGTH, rssm.stoch, rssm.classes)
    assert out["post_logits"].shape == out["prior_logits"].shape == out["z"].shape
    assert out["features"].shape == (B, LENGTH, rssm.deter + rssm.stoch * rssm.classes)
    torch.testing.assert_close(out["z"].sum(-1), torch.ones(B, LENGTH, rssm.stoch))


def test_two_dimensional_and_mismatched_input_raise(world_model):
    obs, prev_actions, is_first = _inputs()
    with pytest.raises(ValueError, match="time axis"):
        world_model.observe({"obs": obs[:, 0]}, prev_actions[:, 0], is_first[:, 0])
    with pytest.raises(ValueError, match="observation 'obs'"):
        world_model.observe({"obs": obs[:, 0]}, prev_actions, is_first)
    with pytest.raises(ValueError, match="prev_actions"):
        world_model.observe({"obs": obs}, prev_actions[:, :-1], is_first)
    with pytest.raises(ValueError, match="observation 'obs'"):
        world_model.observe({"obs": obs[:2]}, prev_actions, is_first)
    with pytest.raises(ValueError, match="keys"):
        world_model.observe({"image": obs}, prev_actions, is_first)


def test_image_and_dense_observe_and_decode_shapes():
    wm = DreamerV2Model(
        IMAGE_DENSE_SPACE, BOX_ACTIONS, {"model_size": "nano", "seed": 0}
    ).world_model
    batch = random_batch(IMAGE_DENSE_SPACE, BOX_ACTIONS, 2, 4)
    out = wm.observe(batch["obs"], batch["prev_actions"], batch["is_first"])
    decoded = wm.decode(out["features"])
    assert decoded["image"].shape == (2, 4, 64, 64, 3)
    assert decoded["dense"].shape == (2, 4, 7)
