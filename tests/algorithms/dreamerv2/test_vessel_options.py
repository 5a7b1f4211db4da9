"""Options beyond DreamerV2's defaults: the rangefinder encoder, DreamerV3 return normalisation,
and the per-dimension actor entropy that diagnoses a saturated actor."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
import torch

from auv_ray.algorithms.dreamerv2 import losses as L
from auv_ray.algorithms.dreamerv2.distributions import TruncatedNormalActor
from auv_ray.algorithms.dreamerv2.dreamer_model import DreamerV2Model
from auv_ray.algorithms.dreamerv2.networks.ray_encoder import RayEncoder, ray_output_size

from ._model_inputs import BOX_ACTIONS, VECTOR_SPACE, random_batch

LIDAR_DENSE_SPACE = gym.spaces.Dict(
    {
        "dense": gym.spaces.Box(-1.0, 1.0, (7,), np.float32),
        "lidar": gym.spaces.Box(-1.0, 1.0, (3, 256), np.float32),
    }
)


def make_model(obs_space, **overrides):
    return DreamerV2Model(obs_space, BOX_ACTIONS, {"model_size": "nano", "seed": 0, **overrides})


# ------------------------------------------------------------------ rangefinder encoder
def test_ray_encoder_is_equivariant_to_rotating_the_sweep():
    """Circular padding: rotating the rays by one output stride (2^4 = 16 rays) rotates the
    feature map by exactly one position, also across the seam between ray 255 and ray 0."""
    torch.manual_seed(0)
    encoder = RayEncoder(channels=3, num_rays=256, depth=2)
    rays = torch.randn(4, 3, 256)
    features = encoder.net(rays)  # [N, 8d, 16]
    rotated = encoder.net(torch.roll(rays, shifts=16, dims=-1))
    torch.testing.assert_close(rotated, torch.roll(features, shifts=1, dims=-1))
    assert ray_output_size(256) == 16 and encoder.embed_dim == 16 * 16


def test_ray_encoder_with_zero_padding_would_break_the_seam():
    """The equivariance above is a property of the circular padding, not of any CNN."""
    torch.manual_seed(0)
    encoder = RayEncoder(channels=3, num_rays=256, depth=2)
    for module in encoder.net:
        if isinstance(module, torch.nn.Conv1d):
            module.padding_mode = "zeros"
    rays = torch.randn(4, 3, 256)
    rotated = encoder.net(torch.roll(rays, shifts=16, dims=-1))
    assert not torch.allclose(rotated, torch.roll(encoder.net(rays), shifts=1, dims=-1))


@pytest.mark.parametrize("ray_depth", [4, 0])
def test_lidar_observations_train_with_the_ray_encoder_or_flattened(ray_depth):
    model = make_model(LIDAR_DENSE_SPACE, ray_depth=ray_depth)
    encoder = model.world_model.encoder
    assert (encoder.ray_cnn is not None) == bool(ray_depth)
    assert encoder.flat_ray_keys == ([] if ray_depth else ["lidar"])
    batch = random_batch(LIDAR_DENSE_SPACE, BOX_ACTIONS, 2, 5)
    losses, metrics = model.compute_losses(batch, {"horizon": 3})
    assert torch.isfinite(metrics["wm/loss_lidar"]) and metrics["wm/loss_lidar"] > 0
    losses["world_model"].backward()
    first_conv = encoder.ray_cnn.net[0] if ray_depth else encoder.mlp.net[0]
    assert first_conv.weight.grad is not None and first_conv.weight.grad.abs().sum() > 0
    decoded = model.world_model.decode(
        model.world_model.observe(batch["obs"], batch["prev_actions"], batch["is_first"])[
            "features"
        ]
    )
    assert decoded["lidar"].shape == (2, 5, 3, 256)


def test_ray_encoder_rejects_too_few_rays():
    with pytest.raises(ValueError, match="at least 16 rays"):
        RayEncoder(channels=3, num_rays=8, depth=2)


def test_negative_ray_depth_is_refused():
    with pytest.raises(ValueError, match="ray_depth"):
        make_model(LIDAR_DENSE_SPACE, ray_depth=-1)


# ------------------------------------------------------------------ return normalisation
def test_percentile_range_matches_numpy():
    returns = torch.randn(50, 15, generator=torch.Generator().manual_seed(1)) * 7.0
    expected = np.percentile(returns.numpy(), 95) - np.percentile(returns.numpy(), 5)
    assert float(L.return_percentile_range(returns)) == pytest.approx(expected, rel=1e-5)


def scale_value_heads(model: DreamerV2Model, factor: float) -> None:
    """Multiplies the imagined rewards and values (output layers of the reward head and the
    critics), so that the λ-returns span a range ``factor`` times as wide."""
    with torch.no_grad():
        for head in (model.world_model.reward_head, model.critic, model.slow_critic):
            last = head.net.net[-1]
            last.weight.mul_(factor)
            last.bias.mul_(factor)


def test_return_normalisation_updates_the_ema_and_scales_the_actor_gradient():
    model = make_model(VECTOR_SPACE)
    scale_value_heads(model, 300.0)
    batch = random_batch(VECTOR_SPACE, BOX_ACTIONS, 3, 6)
    config = {"horizon": 4, "return_norm_decay": 0.0}

    def actor_grad(normalise: bool) -> float:
        model.zero_grad(set_to_none=True)
        state = {k: v.clone() for k, v in model.state_dict().items()}
        generator_state = model.get_rng_state()
        losses, metrics = model.compute_losses(batch, {**config, "return_normalization": normalise})
        losses["actor"].backward()
        model.load_state_dict(state)
        model.set_rng_state(generator_state)
        grad = sum(float(p.grad.abs().sum()) for p in model.actor.parameters())
        return grad, metrics

    plain, plain_metrics = actor_grad(False)
    assert float(model.return_range_ema) == 0.0
    assert "imagined/return_scale" not in plain_metrics
    normalised, metrics = actor_grad(True)
    scale = float(metrics["imagined/return_scale"])
    # With decay 0 the EMA is this batch's 5–95 % range, far above the limit of 1.
    assert scale == pytest.approx(float(metrics["imagined/return_range_ema"])) and scale > 1.0
    # Only the (dynamics) return term shrinks by 1/scale; the entropy term keeps its weight.
    assert normalised < plain / 2.0


def test_return_normalisation_never_scales_returns_up():
    scale = torch.tensor(1.0)
    returns, baseline = L.normalised_returns(torch.ones(3), torch.zeros(3), scale)
    torch.testing.assert_close(returns, torch.ones(3))
    model = make_model(VECTOR_SPACE)
    scale_value_heads(model, 1e-4)  # a tiny return range: the limit 1.0 applies
    batch = random_batch(VECTOR_SPACE, BOX_ACTIONS, 2, 4)
    _, metrics = model.compute_losses(batch, {"horizon": 3, "return_normalization": True})
    assert float(metrics["imagined/return_scale"]) == 1.0


# ------------------------------------------------------------------ entropy per dimension
def test_entropy_per_dimension_sums_to_the_entropy_and_marks_saturation():
    raw = torch.tensor([[0.3, -0.2, 0.1, 0.4], [20.0, -20.0, -50.0, -50.0]])
    dist = TruncatedNormalActor(raw, min_std=0.1)
    per_dim = dist.entropy_per_dim()
    torch.testing.assert_close(per_dim.sum(-1), dist.entropy())
    # Location at a bound, scale at min_std: a half-normal of σ 0.1, entropy ½·ln(πe·σ²/2).
    saturated = 0.5 * math.log(math.pi * math.e * 0.01 / 2.0)
    scale = float(2.0 * torch.sigmoid(torch.tensor(-25.0)) + 0.1)
    expected = 0.5 * math.log(math.pi * math.e * scale**2 / 2.0)
    torch.testing.assert_close(per_dim[1], torch.full((2,), expected), atol=1e-4, rtol=0)
    assert saturated == pytest.approx(-1.577, abs=1e-3)


def test_actor_entropy_per_dimension_is_a_metric():
    model = make_model(VECTOR_SPACE)
    _, metrics = model.compute_losses(random_batch(VECTOR_SPACE, BOX_ACTIONS, 2, 4), {"horizon": 3})
    per_dim = [float(metrics[f"actor/entropy_dim{i}"]) for i in range(2)]
    assert sum(per_dim) == pytest.approx(float(metrics["actor/entropy"]), rel=1e-5)
