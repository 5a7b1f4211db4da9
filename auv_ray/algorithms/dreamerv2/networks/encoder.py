"""Multi-modal observation encoder (official ``common/nets.py::Encoder``).

Image keys (3-D, HWC as the environment gives them, values in [0, 255]) are mapped to [−0.5, 0.5]
(``x/255 − 0.5``) in CHW layout (:meth:`MultiEncoder.preprocess`), concatenated along channels and
passed through 4 × Conv2d(kernel 4,
stride 2, 'valid') + ELU with depths d, 2d, 4d, 8d (64 → 31 → 14 → 6 → 2). Vector keys (1-D) are
concatenated and passed through an ELU MLP. Rangefinder keys (2-D ``[channels, rays]``) go
through :class:`RayEncoder`, a 1-D CNN with circular padding (not part of DreamerV2), or, with
``ray_depth`` 0, are flattened into the vector MLP. The embedding is the concatenation of the
CNN, rangefinder and MLP features.
"""

from __future__ import annotations

import torch
from torch import nn

from auv_ray.algorithms.dreamerv2.networks.mlp import MLP
from auv_ray.algorithms.dreamerv2.networks.ray_encoder import RayEncoder

CNN_KERNELS = (4, 4, 4, 4)


def split_keys(shapes: dict[str, tuple[int, ...]]) -> tuple[list[str], list[str], list[str]]:
    """Image keys (3-D HWC shapes), vector keys (1-D) and rangefinder keys (2-D ``[C, rays]``);
    anything else is an error."""
    image_keys, vector_keys, ray_keys = [], [], []
    for key, shape in shapes.items():
        if len(shape) == 3:
            image_keys.append(key)
        elif len(shape) == 1:
            vector_keys.append(key)
        elif len(shape) == 2:
            ray_keys.append(key)
        else:
            raise ValueError(
                f"observation {key!r} has shape {shape}; DreamerV2 supports 1-D vectors, 2-D "
                "[channels, rays] rangefinders and 3-D HWC images only"
            )
    if image_keys:
        spatial = {shapes[k][:2] for k in image_keys}
        if len(spatial) != 1:
            raise ValueError(f"all image observations must share height and width, got {spatial}")
    if len({shapes[k][1] for k in ray_keys}) > 1:
        raise ValueError("all rangefinder observations must have the same number of rays")
    return image_keys, vector_keys, ray_keys


def preprocess_image(image_NHWC: torch.Tensor) -> torch.Tensor:
    """Pixel values in [0, 255] (uint8 or float), HWC → a new float tensor NCHW in [−0.5, 0.5]."""
    image_NCHW = image_NHWC.permute(0, 3, 1, 2).to(
        torch.float32, memory_format=torch.contiguous_format, copy=True
    )
    return image_NCHW.div_(255.0).sub_(0.5)


def conv_output_size(size: int) -> int:
    """Spatial size after the encoder's four 'valid' stride-2 convolutions."""
    for kernel in CNN_KERNELS:
        size = (size - kernel) // 2 + 1
    return size


class MultiEncoder(nn.Module):
    """Encodes a dict of ``[N, ...]`` observations into ``[N, embed_dim]``."""

    def __init__(
        self,
        shapes: dict[str, tuple[int, ...]],
        cnn_depth: int,
        mlp_units: int,
        mlp_layers: int,
        ray_depth: int = 0,
    ):
        super().__init__()
        self.image_keys, self.vector_keys, self.ray_keys = split_keys(shapes)
        self.embed_dim = 0
        self.cnn: nn.Sequential | None = None
        self.ray_cnn: RayEncoder | None = None
        self.mlp: MLP | None = None
        # Rangefinder keys flattened into the MLP (ray_depth 0), else encoded by the 1-D CNN.
        self.flat_ray_keys = [] if ray_depth else list(self.ray_keys)
        if self.image_keys:
            height, width = shapes[self.image_keys[0]][:2]
            channels = sum(shapes[k][2] for k in self.image_keys)
            layers: list[nn.Module] = []
            in_channels = channels
            for index, kernel in enumerate(CNN_KERNELS):
                out_channels = 2**index * cnn_depth
                layers += [
                    nn.Conv2d(in_channels, out_channels, kernel, stride=2),
                    nn.ELU(inplace=True),
                ]
                in_channels = out_channels
            self.cnn = nn.Sequential(*layers)
            out_h, out_w = conv_output_size(height), conv_output_size(width)
            if out_h < 1 or out_w < 1:
                raise ValueError(f"images of {height}×{width} are too small for the 4-layer CNN")
            self.embed_dim += in_channels * out_h * out_w
        if self.ray_keys and ray_depth:
            channels = sum(shapes[k][0] for k in self.ray_keys)
            self.ray_cnn = RayEncoder(channels, shapes[self.ray_keys[0]][1], ray_depth)
            self.embed_dim += self.ray_cnn.embed_dim
        if self.vector_keys or self.flat_ray_keys:
            vector_dim = sum(shapes[k][0] for k in self.vector_keys)
            vector_dim += sum(shapes[k][0] * shapes[k][1] for k in self.flat_ray_keys)
            self.mlp = MLP(vector_dim, mlp_units, mlp_layers)
            self.embed_dim += self.mlp.out_dim

    def preprocess(self, obs: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        """Raw ``[N, ...]`` observations → network inputs: images float NCHW in [−0.5, 0.5],
        vectors float. These are also the decoder's targets."""
        return {
            key: preprocess_image(value) if key in self.image_keys else value.to(torch.float32)
            for key, value in obs.items()
        }

    def encode(self, inputs: dict[str, torch.Tensor]) -> torch.Tensor:
        """Embedding ``[N, embed_dim]`` of preprocessed inputs."""
        parts = []
        if self.cnn is not None:
            images = [inputs[k] for k in self.image_keys]
            image_NCHW = torch.cat(images, dim=1) if len(images) > 1 else images[0]
            parts.append(self.cnn(image_NCHW).flatten(1))
        if self.ray_cnn is not None:
            rays = [inputs[k] for k in self.ray_keys]
            parts.append(self.ray_cnn(torch.cat(rays, dim=1) if len(rays) > 1 else rays[0]))
        if self.mlp is not None:
            vectors = [inputs[k] for k in self.vector_keys]
            vectors += [inputs[k].flatten(1) for k in self.flat_ray_keys]
            parts.append(self.mlp(torch.cat(vectors, dim=-1) if len(vectors) > 1 else vectors[0]))
        return torch.cat(parts, dim=-1) if len(parts) > 1 else parts[0]

    def forward(self, obs: dict[str, torch.Tensor]) -> torch.Tensor:
        """Embedding ``[N, embed_dim]`` of raw observations (images HWC)."""
        return self.encode(self.preprocess(obs))
