"""Rangefinder encoder: a 1-D CNN over the rays of ``[channels, rays]`` observations.

A rangefinder sweeping 360° has no first or last ray: ray 0 neighbours ray N−1. Every layer is a
``Conv1d`` (kernel 5, stride 2) with *circular* padding, so an obstacle seen across the seam is
encoded like one seen anywhere else, and the embedding keeps the bearing (no global pooling).
Depths d, 2d, 4d, 8d; 256 rays → 128 → 64 → 32 → 16. This is the convolutional rangefinder
encoder proposed as future work in the thesis (§7.2.1); it is not part of DreamerV2.
"""

from __future__ import annotations

import torch
from torch import nn

RAY_KERNEL = 5
RAY_LAYERS = 4


def ray_output_size(num_rays: int) -> int:
    """Rays left after the encoder's stride-2 circular convolutions."""
    size = num_rays
    for _ in range(RAY_LAYERS):
        size = (size + 2 * (RAY_KERNEL // 2) - RAY_KERNEL) // 2 + 1
    return size


class RayEncoder(nn.Module):
    """``[N, channels, rays]`` → ``[N, embed_dim]`` with ``embed_dim = 8d · ray_output_size``."""

    def __init__(self, channels: int, num_rays: int, depth: int):
        super().__init__()
        if ray_output_size(num_rays) < 1 or num_rays < 2**RAY_LAYERS:
            raise ValueError(
                f"the rangefinder encoder needs at least {2**RAY_LAYERS} rays, got {num_rays}"
            )
        layers: list[nn.Module] = []
        in_channels = channels
        for index in range(RAY_LAYERS):
            out_channels = 2**index * depth
            layers += [
                nn.Conv1d(
                    in_channels,
                    out_channels,
                    RAY_KERNEL,
                    stride=2,
                    padding=RAY_KERNEL // 2,
                    padding_mode="circular",
                ),
                nn.ELU(inplace=True),
            ]
            in_channels = out_channels
        self.net = nn.Sequential(*layers)
        self.embed_dim = in_channels * ray_output_size(num_rays)

    def forward(self, rays_N_C_R: torch.Tensor) -> torch.Tensor:
        return self.net(rays_N_C_R).flatten(1)
