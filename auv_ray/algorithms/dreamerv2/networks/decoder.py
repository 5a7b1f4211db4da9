"""Multi-modal observation decoder (official ``common/nets.py::Decoder``).

Images: Linear(features → 32·d) → 1×1 map → ConvTranspose2d kernels 5, 5, 6, 6, stride 2, depths
4d, 2d, d, C with ELU between (1 → 5 → 13 → 30 → 64), split back into the image keys. Predictions are
the means of unit-variance Normals in the preprocessed space [−0.5, 0.5], in NCHW layout like the
encoder's preprocessed inputs (the world model's ``decode`` returns HWC). Vectors: an
ELU MLP trunk shared by all vector and rangefinder keys and one linear output layer per key
(a rangefinder key's ``[channels, rays]`` prediction is that layer's output reshaped).
"""

from __future__ import annotations

import math
from typing import cast

import torch
from torch import nn
from torch.profiler import record_function

from auv_ray.algorithms.dreamerv2.networks.encoder import split_keys
from auv_ray.algorithms.dreamerv2.networks.mlp import MLP

DECONV_KERNELS = (5, 5, 6, 6)


def deconv_output_size() -> int:
    """Spatial size produced by the decoder's transposed convolutions from a 1×1 map."""
    size = 1
    for kernel in DECONV_KERNELS:
        size = (size - 1) * 2 + kernel
    return size


class MultiDecoder(nn.Module):
    """Decodes features ``[N, feature_dim]`` into per-key means (images ``[N, C, H, W]``)."""

    def __init__(
        self,
        feature_dim: int,
        shapes: dict[str, tuple[int, ...]],
        cnn_depth: int,
        mlp_units: int,
        mlp_layers: int,
    ):
        super().__init__()
        self.shapes = dict(shapes)
        self.image_keys, vector_keys, ray_keys = split_keys(shapes)
        self.vector_keys = vector_keys + ray_keys  # decoded by the MLP, reshaped per key
        self.cnn_in: nn.Linear | None = None
        self.cnn: nn.Sequential | None = None
        self.mlp: MLP | None = None
        self.vector_out = nn.ModuleDict()
        if self.image_keys:
            height, width = shapes[self.image_keys[0]][:2]
            if (height, width) != (deconv_output_size(),) * 2:
                raise ValueError(
                    f"the image decoder produces {deconv_output_size()}×{deconv_output_size()} "
                    f"images; observation images are {height}×{width}"
                )
            channels = sum(shapes[k][2] for k in self.image_keys)
            self.cnn_in = nn.Linear(feature_dim, 32 * cnn_depth)
            depths = [4 * cnn_depth, 2 * cnn_depth, cnn_depth, channels]
            layers: list[nn.Module] = []
            in_channels = 32 * cnn_depth
            for index, (kernel, out_channels) in enumerate(
                zip(DECONV_KERNELS, depths, strict=True)
            ):
                layers.append(nn.ConvTranspose2d(in_channels, out_channels, kernel, stride=2))
                if index < len(DECONV_KERNELS) - 1:
                    layers.append(nn.ELU(inplace=True))
                in_channels = out_channels
            self.cnn = nn.Sequential(*layers)
        if self.vector_keys:
            self.mlp = MLP(feature_dim, mlp_units, mlp_layers)
            for key in self.vector_keys:
                out_dim = math.prod(shapes[key])
                self.vector_out[key] = nn.Linear(self.mlp.out_dim, out_dim)

    def _deconv_from_vector(self, x_N_D: torch.Tensor) -> torch.Tensor:
        """The transposed-convolution stack applied to a 1×1 map with ``D`` channels.

        On a 1×1 input the first transposed convolution is exactly a matrix product with its
        weight reshaped to ``[D, C·k·k]``; computing it as one GEMM gives the same result several
        times faster on CPU than the generic transposed-convolution kernel.
        """
        cnn = cast(nn.Sequential, self.cnn)  # called only when there are image keys
        first = cast(nn.ConvTranspose2d, cnn[0])
        weight, bias = first.weight, cast(torch.Tensor, first.bias)  # [D, C, k, k], [C]
        channels, kernel = weight.shape[1], weight.shape[2]
        x = (x_N_D @ weight.reshape(weight.shape[0], -1)).view(-1, channels, kernel, kernel)
        x = x + bias.view(1, channels, 1, 1)
        return cnn[1:](x)

    def forward(self, features: torch.Tensor) -> dict[str, torch.Tensor]:
        with record_function("dreamer/decoder"):
            return self._decode(features)

    def _decode(self, features: torch.Tensor) -> dict[str, torch.Tensor]:
        out: dict[str, torch.Tensor] = {}
        if self.cnn is not None and self.cnn_in is not None:
            image_NCHW = self._deconv_from_vector(self.cnn_in(features))
            sizes = [self.shapes[k][2] for k in self.image_keys]
            for key, part in zip(self.image_keys, image_NCHW.split(sizes, dim=1), strict=True):
                out[key] = part.float()
        if self.mlp is not None:
            trunk = self.mlp(features)
            for key in self.vector_keys:
                out[key] = self.vector_out[key](trunk).view(-1, *self.shapes[key]).float()
        return out
