"""Shapes and formulas of the DreamerV2 building blocks."""

from __future__ import annotations

import pytest
import torch

from auv_ray.algorithms.dreamerv2.networks.decoder import MultiDecoder
from auv_ray.algorithms.dreamerv2.networks.encoder import MultiEncoder, conv_output_size
from auv_ray.algorithms.dreamerv2.networks.rssm import LayerNormGRUCell


def test_gru_cell_matches_the_official_formula():
    torch.manual_seed(0)
    cell = LayerNormGRUCell(input_dim=3, deter=4)
    x, h = torch.randn(2, 3), torch.randn(2, 4)
    parts = torch.nn.functional.layer_norm(
        torch.cat([x, h], -1) @ cell.linear.weight.T + cell.linear.bias,
        (12,),
        cell.norm.weight,
        cell.norm.bias,
        eps=1e-3,
    )
    reset, cand, update = parts[:, :4], parts[:, 4:8], parts[:, 8:]
    cand = torch.tanh(torch.sigmoid(reset) * cand)
    update = torch.sigmoid(update - 1.0)
    torch.testing.assert_close(cell(x, h), update * cand + (1 - update) * h)


def test_encoder_cnn_sizes_and_preprocessing():
    assert conv_output_size(64) == 2
    encoder = MultiEncoder(
        {"image": (64, 64, 3), "dense": (7,)}, cnn_depth=48, mlp_units=400, mlp_layers=4
    )
    assert encoder.embed_dim == 2 * 2 * 384 + 400
    x = torch.zeros(1, 64, 64, 3, dtype=torch.uint8)
    sizes = []
    h = x.float().permute(0, 3, 1, 2)
    for layer in encoder.cnn:
        h = layer(h)
        if isinstance(layer, torch.nn.Conv2d):
            sizes.append(h.shape[-1])
    assert sizes == [31, 14, 6, 2]
    out = encoder({"image": x, "dense": torch.zeros(1, 7)})
    assert out.shape == (1, encoder.embed_dim)
    inputs = encoder.preprocess(
        {"image": torch.full((1, 64, 64, 3), 255, dtype=torch.uint8), "dense": torch.zeros(1, 7)}
    )
    assert inputs["image"].shape == (1, 3, 64, 64)
    torch.testing.assert_close(inputs["image"], torch.full((1, 3, 64, 64), 0.5))


def test_decoder_upsamples_1_5_13_30_64_and_returns_hwc():
    decoder = MultiDecoder(
        20, {"image": (64, 64, 3), "dense": (7,)}, cnn_depth=4, mlp_units=8, mlp_layers=2
    )
    h = decoder.cnn_in(torch.zeros(1, 20))[..., None, None]
    sizes = []
    for layer in decoder.cnn:
        h = layer(h)
        if isinstance(layer, torch.nn.ConvTranspose2d):
            sizes.append(h.shape[-1])
    assert sizes == [5, 13, 30, 64]
    features = torch.randn(6, 20, generator=torch.Generator().manual_seed(0))
    out = decoder(features)
    assert out["image"].shape == (6, 3, 64, 64) and out["dense"].shape == (6, 7)
    # The first transposed convolution, computed as a matrix product, equals the module's own.
    torch.testing.assert_close(out["image"], decoder.cnn(decoder.cnn_in(features)[..., None, None]))


def test_unsupported_observation_shapes_are_rejected():
    with pytest.raises(ValueError, match="1-D vectors, 2-D"):
        MultiEncoder({"volume": (2, 8, 8, 1)}, 4, 8, 1)
    with pytest.raises(ValueError, match="64×64"):
        MultiDecoder(10, {"image": (32, 32, 3)}, 4, 8, 1)
