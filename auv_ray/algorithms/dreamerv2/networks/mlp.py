"""Plain ELU multilayer perceptron (official ``common/nets.py::MLP``, norm none)."""

from __future__ import annotations

import torch
from torch import nn


class MLP(nn.Module):
    """``layers`` × (Linear(units) + ELU), then an optional linear output layer.

    Args:
        in_dim: input features.
        units, layers: hidden width and number of hidden layers.
        out_dim: size of the final linear layer; ``None`` ends with the last ELU (encoder trunks).
    """

    def __init__(self, in_dim: int, units: int, layers: int, out_dim: int | None = None):
        super().__init__()
        modules: list[nn.Module] = []
        width = in_dim
        for _ in range(layers):
            modules += [nn.Linear(width, units), nn.ELU(inplace=True)]
            width = units
        if out_dim is not None:
            modules.append(nn.Linear(width, out_dim))
            width = out_dim
        self.net = nn.Sequential(*modules)
        self.out_dim = width

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.net(x)
