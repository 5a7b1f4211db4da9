"""Helpers for code that runs under ``torch.autocast`` (the ``precision="bfloat16"`` setting)."""

from __future__ import annotations

import torch


def autocast_input(x: torch.Tensor) -> torch.Tensor:
    """``x`` in the autocast dtype when autocast is on (else ``x`` itself).

    These are the values the matrix products would cast ``x`` to; casting once lets every
    consumer of ``x`` share the cast instead of repeating it.
    """
    device = x.device.type
    if torch.is_autocast_enabled(device):
        return x.to(torch.get_autocast_dtype(device))
    return x
