"""Straight-through one-hot and truncated-normal actor distributions."""

from __future__ import annotations

import pytest
import torch
import torch.nn.functional as F

from auv_ray.algorithms.dreamerv2 import distributions
from auv_ray.algorithms.dreamerv2.distributions import (
    OneHotStraightThrough,
    TruncatedNormalActor,
    categorical_kl,
)


def test_one_hot_sample_is_one_hot_forward_and_probs_gradient_backward():
    logits = torch.randn(5, 4, 6, generator=torch.Generator().manual_seed(0), requires_grad=True)
    dist = OneHotStraightThrough(logits)
    sample = dist.sample(torch.Generator().manual_seed(1))
    assert torch.all((sample == 0) | (sample == 1))
    torch.testing.assert_close(sample.sum(-1), torch.ones(5, 4))
    weights = torch.randn(5, 4, 6, generator=torch.Generator().manual_seed(2))
    (grad_sample,) = torch.autograd.grad((sample * weights).sum(), logits)
    (grad_probs,) = torch.autograd.grad((torch.softmax(logits, -1) * weights).sum(), logits)
    torch.testing.assert_close(grad_sample, grad_probs)


def test_one_hot_sampling_follows_probs_and_is_seeded():
    logits = torch.log(torch.tensor([0.1, 0.6, 0.3])).expand(20000, 3)
    dist = OneHotStraightThrough(logits)
    first = dist.sample(torch.Generator().manual_seed(7))
    again = dist.sample(torch.Generator().manual_seed(7))
    assert torch.equal(first, again)
    freq = first.mean(0)
    torch.testing.assert_close(freq, torch.tensor([0.1, 0.6, 0.3]), atol=0.015, rtol=0)
    assert torch.equal(dist.mode()[0], torch.tensor([0.0, 1.0, 0.0]))


def test_one_hot_sampling_never_draws_a_class_of_zero_probability():
    # exp(-200) underflows to exactly 0 in float32: first, middle and last class.
    logits = torch.tensor([[-200.0, 0.0, 0.0], [0.0, -200.0, 0.0], [0.0, 0.0, -200.0]])
    dist = OneHotStraightThrough(logits.repeat(20000, 1, 1))
    assert torch.all(dist.probs.diagonal(dim1=-2, dim2=-1) == 0)
    freq = dist.sample(torch.Generator().manual_seed(5)).mean(0)
    assert torch.all(freq.diagonal() == 0)
    torch.testing.assert_close(freq.sum(-1), torch.ones(3))
    torch.testing.assert_close(freq, (1 - torch.eye(3)) / 2, atol=0.015, rtol=0)


def test_one_hot_sampling_of_many_classes_follows_probs():
    probs = torch.softmax(torch.randn(32, generator=torch.Generator().manual_seed(4)) * 2, -1)
    sample = OneHotStraightThrough(probs.log().expand(100000, 32)).sample(
        torch.Generator().manual_seed(6)
    )
    torch.testing.assert_close(sample.mean(0), probs, atol=0.006, rtol=0)


@pytest.mark.parametrize("shape", [(3, 4, 5), (800, 16, 16), (300, 2, 300)])
def test_large_and_small_samples_take_the_same_index_and_one_hot(shape, monkeypatch):
    # Large samples count in bytes and fill a flat buffer; small ones sum bools and scatter.
    # (300 classes do not fit a byte: that count stays int64.)
    gen = torch.Generator().manual_seed(8)
    probs = torch.softmax(torch.randn(shape, generator=gen), -1)
    cdf = probs.cumsum(-1)
    uniform = torch.rand(shape[:-1] + (1,), generator=gen) * cdf[..., -1:]
    want_index = (cdf <= uniform).sum(-1).clamp(max=shape[-1] - 1)
    want = F.one_hot(want_index, shape[-1]).float()
    for threshold in (1, 10**9):
        monkeypatch.setattr(distributions, "_LARGE_SAMPLE", threshold)
        index = distributions._count_at_most(cdf, uniform)
        assert index.dtype == torch.int64 and torch.equal(index, want_index)
        for dtype in (torch.float32, torch.bfloat16):
            one_hot = distributions._OneHotStraightThroughFn.apply(probs, index, dtype)
            assert one_hot.dtype == dtype and torch.equal(one_hot.float(), want)


def test_a_bfloat16_sample_is_the_float32_sample_with_a_float32_gradient():
    logits = torch.randn(6, 4, 16, generator=torch.Generator().manual_seed(0), requires_grad=True)
    dist = OneHotStraightThrough(logits)
    want = dist.sample(torch.Generator().manual_seed(1))
    got = dist.sample(torch.Generator().manual_seed(1), torch.bfloat16)
    assert got.dtype == torch.bfloat16 and torch.equal(got.float(), want.detach())
    weights = torch.randn(6, 4, 16, generator=torch.Generator().manual_seed(2))
    (grad,) = torch.autograd.grad(
        (got * weights.bfloat16()).float().sum(), logits, retain_graph=True
    )
    assert grad.dtype == torch.float32
    (grad_probs,) = torch.autograd.grad((dist.probs * weights.bfloat16().float()).sum(), logits)
    torch.testing.assert_close(grad, grad_probs)


@pytest.mark.parametrize("classes", [4, 16, 32])
def test_probabilities_and_log_probabilities_agree_for_few_and_many_classes(classes):
    # Fewer than 16 classes take exp(log_softmax), more take softmax (the faster one on CPU).
    logits = torch.randn(5, classes, generator=torch.Generator().manual_seed(3))
    dist = OneHotStraightThrough(logits)
    torch.testing.assert_close(dist.probs, torch.softmax(logits, -1))
    torch.testing.assert_close(dist.log_probs, torch.log_softmax(logits, -1))
    torch.testing.assert_close(
        dist.entropy(), torch.distributions.Categorical(logits=logits).entropy()
    )


def test_one_hot_entropy_and_log_prob():
    probs = torch.tensor([0.2, 0.5, 0.3])
    dist = OneHotStraightThrough(probs.log())
    torch.testing.assert_close(dist.entropy(), -(probs * probs.log()).sum())
    torch.testing.assert_close(dist.log_prob(torch.tensor([0.0, 1.0, 0.0])), probs[1].log())


def test_categorical_kl_matches_torch_and_is_zero_for_equal_logits():
    gen = torch.Generator().manual_seed(3)
    a, b = torch.randn(2, 4, 5, generator=gen), torch.randn(2, 4, 5, generator=gen)
    want = torch.distributions.kl_divergence(
        torch.distributions.Categorical(logits=a), torch.distributions.Categorical(logits=b)
    ).sum(-1)
    torch.testing.assert_close(categorical_kl(a, b), want)
    torch.testing.assert_close(categorical_kl(a, a), torch.zeros(2), atol=1e-6, rtol=0)


def _actor(raw_loc, raw_scale):
    return TruncatedNormalActor(torch.tensor([[raw_loc, raw_scale]]))


def test_truncated_normal_parameterisation_and_bounds():
    dist = _actor(0.5, 0.0)
    torch.testing.assert_close(dist.loc, torch.tanh(torch.tensor([[0.5]])))
    torch.testing.assert_close(dist.scale, torch.tensor([[2 * 0.5 + 0.1]]))  # 2σ(0)+min_std
    raw = torch.randn(4000, 6, generator=torch.Generator().manual_seed(4)) * 3
    samples = TruncatedNormalActor(raw).sample(torch.Generator().manual_seed(5))
    assert samples.abs().max() <= 1 - 1e-6
    assert torch.isfinite(samples).all()


def test_truncated_normal_density_integrates_to_one_and_entropy_matches_numeric():
    for raw_loc, raw_scale in [(0.0, 0.0), (2.0, -3.0), (-1.0, 4.0)]:
        dist = _actor(raw_loc, raw_scale)
        grid = torch.linspace(-1, 1, 20001)[:, None]
        density = dist.log_prob(grid).exp()
        dx = 2 / 20000
        torch.testing.assert_close(density.sum() * dx, torch.tensor(1.0), atol=2e-3, rtol=0)
        numeric_entropy = -(density * density.clamp_min(1e-30).log()).sum() * dx
        torch.testing.assert_close(dist.entropy()[0], numeric_entropy, atol=5e-3, rtol=0)


def test_truncated_normal_samples_match_the_density_and_are_reparameterised():
    raw = torch.tensor([[0.8, -1.0]]).expand(40000, 2).clone().requires_grad_(True)
    dist = TruncatedNormalActor(raw)
    samples = dist.sample(torch.Generator().manual_seed(6))
    grid = torch.linspace(-1, 1, 4001)[:, None]
    density = TruncatedNormalActor(raw[:1].detach()).log_prob(grid).exp()
    mean_numeric = (grid[:, 0] * density).sum() * (2 / 4000)
    torch.testing.assert_close(samples.mean(), mean_numeric, atol=0.01, rtol=0)
    (grad,) = torch.autograd.grad(samples.sum(), raw)
    assert torch.count_nonzero(grad[:, 0]) > 0  # gradient reaches the location parameter
