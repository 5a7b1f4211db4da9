"""Prediction heads on the RSSM features (official ``agent.py`` heads and ``ActorCritic``).

* :class:`ScalarHead` — MLP → one number per state: reward and critic (means of unit-variance
  Normals) and continue (Bernoulli logits of γ·P(continue)).
* :class:`Actor` — MLP → distribution parameters; :meth:`Actor.dist` builds the truncated-normal
  (Box) or straight-through one-hot (Discrete) distribution from them.
"""

from __future__ import annotations

import torch
from torch import nn
from torch.profiler import record_function

from auv_ray.algorithms.dreamerv2.distributions import OneHotStraightThrough, TruncatedNormalActor
from auv_ray.algorithms.dreamerv2.networks.mlp import MLP


class ScalarHead(nn.Module):
    """ELU MLP with a single linear output; ``forward`` returns ``[...]`` (last axis squeezed)."""

    def __init__(self, feature_dim: int, units: int, layers: int):
        super().__init__()
        self.net = MLP(feature_dim, units, layers, out_dim=1)

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        with record_function("dreamer/heads"):
            return self.net(features).squeeze(-1)


class Actor(nn.Module):
    """Policy network π(a | s). ``forward`` returns raw parameters ``[..., P]``.

    Box actions: P = 2·action_dim (raw loc, raw scale), truncated Normal on [−1, 1].
    Discrete actions: P = n logits, one-hot straight-through categorical.
    """

    def __init__(
        self,
        feature_dim: int,
        action_dim: int,
        is_discrete: bool,
        units: int,
        layers: int,
        min_std: float = 0.1,
    ):
        super().__init__()
        self.is_discrete = is_discrete
        self.action_dim = action_dim
        self.min_std = min_std
        out_dim = action_dim if is_discrete else 2 * action_dim
        self.net = MLP(feature_dim, units, layers, out_dim=out_dim)

    def forward(self, features: torch.Tensor) -> torch.Tensor:
        return self.net(features)

    def dist(self, params: torch.Tensor) -> OneHotStraightThrough | TruncatedNormalActor:
        """Action distribution from raw parameters; ``log_prob`` / ``entropy`` return ``[...]``."""
        if self.is_discrete:
            return OneHotStraightThrough(params)
        return TruncatedNormalActor(params, min_std=self.min_std)
