"""Helpers for code that runs under ``torch.autocast`` (the ``precision="bfloat16"`` setting)."""

from __future__ import annotations

from contextlib import contextmanager

import torch
from torch import nn
from torch.nn.utils.stateless import _reparametrize_module


def autocast_dtype(device: torch.device) -> torch.dtype | None:
    """The autocast dtype on ``device``'s type when autocast is on there, else ``None``."""
    if torch.is_autocast_enabled(device.type):
        return torch.get_autocast_dtype(device.type)
    return None


def autocast_input(x: torch.Tensor) -> torch.Tensor:
    """``x`` in the autocast dtype when autocast is on (else ``x`` itself).

    These are the values the matrix products would cast ``x`` to; casting once lets every
    consumer of ``x`` share the cast instead of repeating it.
    """
    dtype = autocast_dtype(x.device)
    return x if dtype is None else x.to(dtype)


@contextmanager
def frozen_weights_cast(module: nn.Module):
    """Within the block, ``module``'s frozen linear layers hold their weights in the autocast dtype.

    Autocast keeps the casts of weights that require gradients for the whole autocast region,
    but casts a frozen weight again at every product: in imagination (world model frozen) each
    step would cast the RSSM's weights anew. The products read the same values either way. A
    no-op without autocast or without frozen linear layers; the parameters are back on exit.
    """
    device = next(module.parameters()).device.type
    if not torch.is_autocast_enabled(device):
        yield
        return
    dtype = torch.get_autocast_dtype(device)
    casts: dict[str, torch.Tensor] = {}
    for name, sub in module.named_modules():
        if isinstance(sub, nn.Linear) and not sub.weight.requires_grad:
            casts[f"{name}.weight"] = sub.weight.to(dtype)
            if sub.bias is not None:
                casts[f"{name}.bias"] = sub.bias.to(dtype)
    with _reparametrize_module(module, casts):
        yield
