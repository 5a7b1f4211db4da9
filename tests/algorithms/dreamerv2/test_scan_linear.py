"""``ScanLinear``: per-step products of one weight, its gradient formed once over all steps."""

from __future__ import annotations

import gc

import pytest
import torch
import torch.nn.functional as F

from auv_ray.algorithms.dreamerv2.dreamer_model import DreamerV2Model
from auv_ray.algorithms.dreamerv2.networks import rssm as rssm_module
from auv_ray.algorithms.dreamerv2.networks import scan_linear
from auv_ray.algorithms.dreamerv2.networks.scan_linear import ScanLinear

from ._model_inputs import BOX_ACTIONS, VECTOR_SPACE, random_batch


@pytest.fixture(autouse=True)
def _any_weight_size(monkeypatch):
    monkeypatch.setattr(scan_linear, "MIN_WEIGHT_SIZE", 0)


def _params(seed: int = 0):
    gen = torch.Generator().manual_seed(seed)
    weight = (torch.randn(6, 6, generator=gen) * 0.5).requires_grad_()
    bias = torch.randn(6, generator=gen).requires_grad_()
    h0 = torch.randn(3, 6, generator=gen).requires_grad_()
    return weight, bias, h0


def _recurrence(product, h0, steps: int = 5) -> torch.Tensor:
    """A loss over all steps of h_t = tanh(product(h_{t−1}))."""
    h, loss = h0, 0.0
    for t in range(steps):
        h = torch.tanh(product(h))
        loss = loss + (t + 1) * h.square().sum()
    return loss


def test_outputs_and_gradients_equal_those_of_f_linear():
    weight, bias, h0 = _params()
    want = _recurrence(lambda x: F.linear(x, weight, bias), h0)
    grads_want = torch.autograd.grad(want, (weight, bias, h0))
    got = _recurrence(ScanLinear(weight, bias), h0)
    assert torch.equal(got, want)
    grads_got = torch.autograd.grad(got, (weight, bias, h0))
    for g, w in zip(grads_got, grads_want, strict=True):
        torch.testing.assert_close(g, w)
    no_bias = _recurrence(ScanLinear(weight), h0)
    (grad,) = torch.autograd.grad(no_bias, weight)
    (grad_want,) = torch.autograd.grad(_recurrence(lambda x: F.linear(x, weight), h0), weight)
    torch.testing.assert_close(grad, grad_want)


def test_each_backward_pass_forms_its_own_gradient():
    weight, bias, h0 = _params()
    (want,) = torch.autograd.grad(_recurrence(lambda x: F.linear(x, weight, bias), h0), weight)
    loss = _recurrence(ScanLinear(weight, bias), h0)
    # A pass that does not need the weight leaves its steps' gradients behind ...
    torch.autograd.grad(loss, h0, retain_graph=True)
    # ... and neither they nor a second pass over the retained graph enter another pass's.
    (first,) = torch.autograd.grad(loss, weight, retain_graph=True)
    (second,) = torch.autograd.grad(loss, weight)
    torch.testing.assert_close(first, want)
    torch.testing.assert_close(second, want)


def test_a_finished_backward_pass_leaves_nothing_alive():
    # The steps keep (g_t, x_t) for the weight's gradient; x_t's graph node must not keep them,
    # or every pass's graph would form a cycle Python's collector cannot free.
    weight, bias, h0 = _params()

    def live_tensors() -> int:
        gc.collect()
        return sum(isinstance(o, torch.Tensor) for o in gc.get_objects())

    counts = []
    for _ in range(4):
        torch.autograd.grad(_recurrence(ScanLinear(weight, bias), h0), (weight, bias))
        counts.append(live_tensors())
    assert counts[1:] == counts[:1] * 3, counts


def test_plain_linear_where_there_is_no_gradient_to_form():
    weight, bias, h0 = _params()
    x = h0.detach()
    assert type(ScanLinear(weight, bias)(x).grad_fn).__name__ == "_StepLinearBackward"
    with torch.no_grad():
        assert ScanLinear(weight, bias)(x).grad_fn is None
    frozen = ScanLinear(weight.detach(), bias.detach())
    assert frozen(h0).grad_fn is not None and "StepLinear" not in type(frozen(h0).grad_fn).__name__
    with torch.autocast("cpu", torch.bfloat16):
        assert ScanLinear(weight, bias)(x).dtype == torch.bfloat16  # autocast's own product
    with pytest.raises(ValueError, match=r"\[N, in\]"):
        ScanLinear(weight)(x.unsqueeze(0))


def test_posterior_scan_gradients_match_the_per_step_products(monkeypatch):
    model = DreamerV2Model(VECTOR_SPACE, BOX_ACTIONS, {"model_size": "nano", "seed": 0})
    batch = random_batch(VECTOR_SPACE, BOX_ACTIONS, 3, 6)
    params = list(model.world_model.parameters())
    rng = model.get_rng_state()

    def world_model_grads():
        model.set_rng_state(rng)  # the same latent samples in both
        losses, _ = model.compute_losses(batch, {"horizon": 3})
        return losses["world_model"], torch.autograd.grad(
            losses["world_model"], params, allow_unused=True
        )

    loss, grads = world_model_grads()
    monkeypatch.setattr(
        rssm_module, "ScanLinear", lambda weight, bias=None: lambda x: F.linear(x, weight, bias)
    )
    loss_want, grads_want = world_model_grads()
    assert torch.equal(loss, loss_want)
    for g, w in zip(grads, grads_want, strict=True):
        if w is None:
            assert g is None
        else:
            torch.testing.assert_close(g, w, rtol=1e-5, atol=1e-6)
