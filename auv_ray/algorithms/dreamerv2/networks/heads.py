"""Prediction heads on the RSSM features (official ``agent.py`` heads and ``ActorCritic``).

* :class:`ScalarHead` — MLP → one number per state: reward and critic (means of unit-variance
  Normals) and continue (Bernoulli logits of γ·P(continue)).
* :class:`Actor` — MLP → distribution parameters; :meth:`Actor.dist` builds the truncated-normal
  (Box) or straight-through one-hot (Discrete) distribution from them.
* :func:`scalar_heads` — several :class:`ScalarHead` on the same features at once: their first
  layers as one matrix product (the features are read once, and the gradient into them is one
  product instead of one per head plus the sums).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import cast

import torch
import torch.nn.functional as F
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
            return _rows(self.net, features).squeeze(-1).float()


def _rows(net: nn.Module, x: torch.Tensor) -> torch.Tensor:
    """``net`` applied to ``x`` ``[..., D]`` as one ``[rows, D]`` matrix (a linear layer on a
    strided 3-D view would otherwise fall back to a batched product per row)."""
    matrix, unflatten = _row_matrix(x)
    return unflatten(net(matrix))


def _row_matrix(x: torch.Tensor):
    """``x`` ``[..., D]`` as a ``[rows, D]`` matrix, and the function that shapes a per-row
    output ``[rows, ...]`` back to ``x``'s leading axes.

    A 3-D ``x`` stored time-major (``[N, T, D]`` as the transpose of a contiguous ``[T, N, D]``,
    as the imagined trajectory is, or a block of its steps) is read in its memory order, without
    a copy; any other ``x`` is reshaped (a copy only where it is not contiguous).
    """
    if x.dim() == 3 and not x.is_contiguous() and x.transpose(0, 1).is_contiguous():
        n, t = x.shape[:2]

        def unflatten_time_major(out: torch.Tensor) -> torch.Tensor:
            return out.reshape(t, n, *out.shape[1:]).transpose(0, 1)

        return x.transpose(0, 1).reshape(-1, x.shape[-1]), unflatten_time_major
    lead = x.shape[:-1]
    return x.reshape(-1, x.shape[-1]), lambda out: out.reshape(*lead, *out.shape[1:])


def scalar_heads(heads: Sequence[ScalarHead], features: torch.Tensor) -> list[torch.Tensor]:
    """``[head(features) for head in heads]`` with one matrix product for all first layers.

    Same values to float rounding as the separate heads, and the same gradients into the
    features and into every head's parameters (frozen heads get none).
    """
    firsts = [cast(nn.Linear, head.net.net[0]) for head in heads]
    if len(heads) < 2 or any(len(head.net.net) < 3 for head in heads):
        return [head(features) for head in heads]
    with record_function("dreamer/heads"):
        x, unflatten = _row_matrix(features)
        weight = torch.cat([layer.weight for layer in firsts])
        bias = torch.cat([layer.bias for layer in firsts])
        # In place on the product, as the MLP's ELUs: no second buffer of rows × all heads' units.
        hidden = F.elu(F.linear(x, weight, bias), inplace=True)
        hidden = hidden.split([f.out_features for f in firsts], -1)
        return [
            unflatten(head.net.net[2:](part)).squeeze(-1).float()
            for head, part in zip(heads, hidden, strict=True)
        ]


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
        return self.net(features).float()

    def dist(self, params: torch.Tensor) -> OneHotStraightThrough | TruncatedNormalActor:
        """Action distribution from raw parameters; ``log_prob`` / ``entropy`` return ``[...]``."""
        if self.is_discrete:
            return OneHotStraightThrough(params)
        return TruncatedNormalActor(params, min_std=self.min_std)
