"""Which observation and action spaces DreamerV2 supports, as one-line error messages."""

from __future__ import annotations

import gymnasium as gym
import numpy as np


def check_spaces(observation_space: gym.Space, action_space: gym.Space) -> list[str]:
    """Returns a message per unsupported part of the spaces (empty when all is fine).

    Observations: a ``Box``, or a ``Dict`` whose sub-spaces are all ``Box`` (images as
    ``(H, W, C)`` uint8 boxes, vectors as 1-D boxes). Actions: ``Discrete``, or a ``Box`` with
    finite bounds (the actor acts in [-1, 1] and RLlib rescales to the bounds).
    """
    errors = []
    if isinstance(observation_space, gym.spaces.Dict):
        for key, space in observation_space.spaces.items():
            if not isinstance(space, gym.spaces.Box):
                errors.append(
                    f"observation_space[{key!r}] is {type(space).__name__}; Dict observations "
                    "must hold only Box sub-spaces"
                )
    elif not isinstance(observation_space, gym.spaces.Box):
        errors.append(
            f"observation_space is {type(observation_space).__name__}; allowed: Box or Dict of Box"
        )
    if isinstance(action_space, gym.spaces.Box):
        if not (np.all(np.isfinite(action_space.low)) and np.all(np.isfinite(action_space.high))):
            errors.append("action_space Box must have finite low/high bounds")
    elif not isinstance(action_space, gym.spaces.Discrete):
        errors.append(f"action_space is {type(action_space).__name__}; allowed: Box or Discrete")
    return errors


def resolve_actor_grad(actor_grad: str, action_space: gym.Space) -> str:
    """Resolves ``"auto"``: REINFORCE for Discrete, dynamics backprop for Box (official
    ``actor_grad: auto``)."""
    if actor_grad != "auto":
        return actor_grad
    return "reinforce" if isinstance(action_space, gym.spaces.Discrete) else "dynamics"
