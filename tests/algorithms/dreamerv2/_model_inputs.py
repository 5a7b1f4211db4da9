"""Spaces and random [B, L] batches shared by the DreamerV2 model tests."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import torch

IMAGE_DENSE_SPACE = gym.spaces.Dict(
    {
        "dense": gym.spaces.Box(-1.0, 1.0, (7,), np.float32),
        "image": gym.spaces.Box(0, 255, (64, 64, 3), np.uint8),
    }
)
VECTOR_SPACE = gym.spaces.Box(-1.0, 1.0, (5,), np.float32)
BOX_ACTIONS = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
DISCRETE_ACTIONS = gym.spaces.Discrete(3)


def random_obs(space: gym.Space, lead: tuple[int, ...], gen: torch.Generator):
    """Random observations of ``space`` with leading dims ``lead`` (dict for Dict spaces)."""
    if isinstance(space, gym.spaces.Dict):
        return {key: random_obs(sub, lead, gen) for key, sub in space.spaces.items()}
    if space.dtype == np.uint8:
        return torch.randint(0, 256, (*lead, *space.shape), generator=gen, dtype=torch.uint8)
    return torch.randn((*lead, *space.shape), generator=gen)


def random_actions(space: gym.Space, lead: tuple[int, ...], gen: torch.Generator) -> torch.Tensor:
    """Float action vectors ``[*lead, A]`` (one-hot for Discrete)."""
    if isinstance(space, gym.spaces.Discrete):
        index = torch.randint(0, int(space.n), lead, generator=gen)
        return torch.nn.functional.one_hot(index, int(space.n)).float()
    return torch.rand((*lead, space.shape[0]), generator=gen) * 2.0 - 1.0


def random_batch(obs_space, action_space, batch: int, length: int, seed: int = 0) -> dict:
    """A replay-like batch in the DreamerV2 alignment: is_first at t = 0, zero prev action there."""
    gen = torch.Generator().manual_seed(seed)
    is_first = torch.zeros(batch, length)
    is_first[:, 0] = 1.0
    prev_actions = random_actions(action_space, (batch, length), gen)
    prev_actions[:, 0] = 0.0
    rewards = torch.randn(batch, length, generator=gen)
    rewards[:, 0] = 0.0
    return {
        "obs": random_obs(obs_space, (batch, length), gen),
        "prev_actions": prev_actions,
        "rewards": rewards,
        "is_first": is_first,
        "is_terminated": torch.zeros(batch, length),
    }


def slice_obs(obs, time_slice: slice):
    if isinstance(obs, dict):
        return {key: value[:, time_slice] for key, value in obs.items()}
    return obs[:, time_slice]
