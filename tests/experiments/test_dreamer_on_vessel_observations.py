"""DreamerV2's model on the vessel's own observations: the flat vector PPO gets, and the full
256-ray rangefinder through the circular 1-D CNN encoder (no Ray: one real rollout, one loss)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
import torch

import auv_ray.envs  # noqa: F401  (registers the auv_ray/* ids)
from auv_ray.algorithms.dreamerv2.dreamer_model import DreamerV2Model

STEPS = 12


def rollout_batch(env: gym.Env) -> dict:
    """One [1, STEPS] window of a seeded random rollout in the DreamerV2 alignment."""
    rng = np.random.default_rng(0)
    obs, _ = env.reset(seed=3)
    observations, prev_actions, rewards = [obs], [np.zeros(2, np.float32)], [0.0]
    for _ in range(STEPS - 1):
        action = rng.uniform(-1.0, 1.0, 2).astype(np.float32)
        obs, reward, *_ = env.step(action)
        observations.append(obs)
        prev_actions.append(action)
        rewards.append(float(reward))

    def stack(values):
        return torch.as_tensor(np.stack(values))[None]

    if isinstance(observations[0], dict):
        obs_B_L = {k: stack([o[k] for o in observations]) for k in observations[0]}
    else:
        obs_B_L = stack(observations)
    is_first = torch.zeros(1, STEPS)
    is_first[:, 0] = 1.0
    return {
        "obs": obs_B_L,
        "prev_actions": stack(prev_actions),
        "rewards": torch.tensor([rewards], dtype=torch.float32),
        "is_first": is_first,
        "is_terminated": torch.zeros(1, STEPS),
    }


@pytest.mark.parametrize(
    ("observation", "loss_keys", "ray_cnn"),
    [
        ({"image": False, "vector": True}, ["obs"], False),
        ({"image": False, "lidar": True}, ["dense", "lidar"], True),
    ],
)
def test_dreamer_learns_from_moving_obstacles_observations(observation, loss_keys, ray_cnn):
    env = gym.make("auv_ray/MovingObstacles-v0", config={"observation": observation})
    model = DreamerV2Model(
        env.observation_space, env.action_space, {"model_size": "nano", "seed": 0}
    )
    assert (model.world_model.encoder.ray_cnn is not None) == ray_cnn
    if ray_cnn:
        assert env.observation_space["lidar"].shape == (3, 256)
    losses, metrics = model.compute_losses(rollout_batch(env), {"horizon": 4})
    for key in loss_keys:
        assert torch.isfinite(metrics[f"wm/loss_{key}"])
    total = sum(losses.values())
    total.backward()
    assert all(torch.isfinite(p.grad).all() for p in model.parameters() if p.grad is not None)
