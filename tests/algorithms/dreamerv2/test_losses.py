"""Pure DreamerV2 loss functions against naive reference implementations."""

from __future__ import annotations

import pytest
import torch

from auv_ray.algorithms.dreamerv2 import losses as L


def naive_lambda_returns(rewards, values, discounts, bootstrap, lambda_):
    """Direct transcription of R_t = r_t + d_t((1−λ)v_{t+1} + λR_{t+1}), R_T = v_T = bootstrap."""
    T = rewards.shape[-1]
    out = torch.zeros_like(rewards)
    for index in torch.cartesian_prod(*[torch.arange(n) for n in rewards.shape[:-1]]):
        idx = tuple(index.view(-1).tolist())
        next_return = bootstrap[idx]
        for t in reversed(range(T)):
            next_value = bootstrap[idx] if t == T - 1 else values[idx + (t + 1,)]
            next_return = rewards[idx + (t,)] + discounts[idx + (t,)] * (
                (1 - lambda_) * next_value + lambda_ * next_return
            )
            out[idx + (t,)] = next_return
    return out


@pytest.mark.parametrize("lambda_", [0.0, 0.3, 0.95, 1.0])
def test_lambda_returns_match_naive_loop(lambda_):
    gen = torch.Generator().manual_seed(1)
    shape = (3, 2, 7)
    rewards = torch.randn(shape, generator=gen)
    values = torch.randn(shape, generator=gen)
    discounts = torch.rand(shape, generator=gen)
    bootstrap = torch.randn(shape[:-1], generator=gen)
    got = L.lambda_returns(rewards, values, discounts, bootstrap, lambda_)
    want = naive_lambda_returns(rewards, values, discounts, bootstrap, lambda_)
    torch.testing.assert_close(got, want)


def test_lambda_zero_is_one_step_td_and_one_is_monte_carlo_with_bootstrap():
    gen = torch.Generator().manual_seed(2)
    rewards, values, discounts = (torch.rand(4, 6, generator=gen) for _ in range(3))
    bootstrap = torch.randn(4, generator=gen)
    next_values = torch.cat([values[:, 1:], bootstrap[:, None]], dim=-1)
    td = L.lambda_returns(rewards, values, discounts, bootstrap, 0.0)
    torch.testing.assert_close(td, rewards + discounts * next_values)
    mc = L.lambda_returns(rewards, values, discounts, bootstrap, 1.0)
    # R_0 = Σ_t (∏_{k<t} d_k) r_t + (∏_k d_k) · bootstrap: values never enter.
    cum = torch.cumprod(torch.cat([torch.ones(4, 1), discounts], dim=-1), dim=-1)
    torch.testing.assert_close(mc[:, 0], (cum[:, :-1] * rewards).sum(-1) + cum[:, -1] * bootstrap)


@pytest.mark.parametrize("lambda_", [0.0, 0.6, 1.0])
def test_lambda_returns_closed_form_for_constant_reward_and_discount(lambda_):
    T, r, d = 10, 0.7, 0.9
    rewards = torch.full((T,), r)
    discounts = torch.full((T,), d)
    # Values at the fixed point v = r / (1 − d) make every return equal v, for any λ.
    fixed = r / (1 - d)
    values = torch.full((T,), fixed)
    got = L.lambda_returns(rewards, values, discounts, torch.tensor(fixed), lambda_)
    torch.testing.assert_close(got, torch.full((T,), fixed))
    # With λ = 1 and another bootstrap v: R_t = r·(1 − dⁿ)/(1 − d) + dⁿ·v, n = T − t steps left.
    v = 2.0
    got = L.lambda_returns(rewards, torch.full((T,), -5.0), discounts, torch.tensor(v), 1.0)
    n = torch.arange(T, 0, -1, dtype=torch.float32)
    torch.testing.assert_close(got, r * (1 - d**n) / (1 - d) + d**n * v)


def test_lambda_returns_reject_bad_shapes_and_lambda():
    x = torch.zeros(2, 3)
    with pytest.raises(ValueError, match="bootstrap"):
        L.lambda_returns(x, x, x, torch.zeros(3), 0.9)
    with pytest.raises(ValueError, match="lambda_"):
        L.lambda_returns(x, x, x, torch.zeros(2), 1.5)


def naive_kl(post_logits, prior_logits):
    """KL per element, summed over latents, by explicit loops over probabilities."""
    q = torch.softmax(post_logits, -1)
    p = torch.softmax(prior_logits, -1)
    out = torch.zeros(post_logits.shape[:-2])
    for index in torch.cartesian_prod(*[torch.arange(n) for n in out.shape]):
        idx = tuple(index.view(-1).tolist())
        total = 0.0
        for s in range(q.shape[-2]):
            for c in range(q.shape[-1]):
                qv, pv = q[idx + (s, c)], p[idx + (s, c)]
                total = total + qv * (torch.log(qv) - torch.log(pv))
        out[idx] = total
    return out


def _logits(seed, scale=2.0):
    gen = torch.Generator().manual_seed(seed)
    post = (scale * torch.randn(3, 4, 5, 6, generator=gen)).requires_grad_(True)
    prior = (scale * torch.randn(3, 4, 5, 6, generator=gen)).requires_grad_(True)
    return post, prior


@pytest.mark.parametrize("free_avg", [True, False])
def test_kl_balanced_loss_value_matches_naive(free_avg):
    post, prior = _logits(3)
    kl = naive_kl(post.detach(), prior.detach())
    free = 1.5
    if free_avg:
        want = 0.8 * max(kl.mean(), free) + 0.2 * max(kl.mean(), free)
    else:
        want = torch.clamp(kl, min=free).mean()
    loss, kl_mean = L.kl_balanced_loss(post, prior, 0.8, free, free_avg)
    torch.testing.assert_close(loss, torch.as_tensor(want, dtype=torch.float32))
    torch.testing.assert_close(kl_mean, kl.mean())


def test_kl_balanced_loss_splits_the_gradient_between_prior_and_posterior():
    post, prior = _logits(4)
    balance = 0.8
    loss, kl_mean = L.kl_balanced_loss(post, prior, balance, free_nats=0.1)
    assert kl_mean > 0.1
    grad_post, grad_prior = torch.autograd.grad(loss, (post, prior))
    full_post, full_prior = torch.autograd.grad(naive_kl(post, prior).mean(), (post, prior))
    torch.testing.assert_close(grad_prior, balance * full_prior)
    torch.testing.assert_close(grad_post, (1 - balance) * full_post)


def test_kl_below_free_nats_gives_zero_gradient_when_averaged():
    post, prior = _logits(5, scale=0.05)
    loss, kl_mean = L.kl_balanced_loss(post, prior, 0.8, free_nats=1.0, free_avg=True)
    assert kl_mean < 1.0
    torch.testing.assert_close(loss, torch.tensor(1.0))
    grad_post, grad_prior = torch.autograd.grad(loss, (post, prior), allow_unused=True)
    for grad in (grad_post, grad_prior):
        assert grad is None or torch.count_nonzero(grad) == 0


def test_continue_target_is_gamma_for_truncated_and_zero_for_terminated():
    is_terminated = torch.tensor([[0.0, 0.0, 1.0]])  # the middle step is a truncation: not terminal
    torch.testing.assert_close(
        L.continue_targets(is_terminated, 0.99), torch.tensor([[0.99, 0.99, 0.0]])
    )


def test_continue_loss_is_bernoulli_nll_of_soft_target():
    logits = torch.tensor([0.3, -1.2, 2.0])
    targets = torch.tensor([0.99, 0.0, 0.99])
    p = torch.sigmoid(logits)
    want = -(targets * p.log() + (1 - targets) * (1 - p).log()).mean()
    torch.testing.assert_close(L.continue_loss(logits, targets), want)


def test_imagination_weights_are_the_shifted_cumulative_product():
    disc = torch.tensor([[0.9, 0.8, 0.7, 0.6], [0.0, 0.99, 0.99, 0.99]])
    weights = L.imagination_weights(disc)
    torch.testing.assert_close(weights[0], torch.tensor([1.0, 0.9, 0.72, 0.504]))
    # A terminated start (disc_0 = 0) zeroes the weight of every later imagined step.
    torch.testing.assert_close(weights[1], torch.tensor([1.0, 0.0, 0.0, 0.0]))


def test_reward_transform_and_unknown_transform():
    rewards = torch.tensor([-3.0, 0.5])
    torch.testing.assert_close(L.transform_rewards(rewards, "tanh"), torch.tanh(rewards))
    torch.testing.assert_close(L.transform_rewards(rewards, "identity"), rewards)
    with pytest.raises(ValueError, match="reward_transform"):
        L.transform_rewards(rewards, "clip")


def test_unit_normal_nll_sums_event_dims():
    pred = torch.zeros(2, 3, 4)
    target = torch.ones(2, 3, 4)
    torch.testing.assert_close(L.unit_normal_nll(pred, target, 2), torch.full((2,), 6.0))


def test_reconstruction_losses_are_half_sse_per_sample_averaged():
    gen = torch.Generator().manual_seed(7)
    pred = {
        "image": torch.randn(4, 3, 2, 2, generator=gen),
        "dense": torch.randn(4, 5, generator=gen),
    }
    target = {k: torch.randn(v.shape, generator=gen) for k, v in pred.items()}
    got = L.reconstruction_losses(pred, target)
    for key in pred:
        per_sample = L.unit_normal_nll(pred[key], target[key], pred[key].dim() - 1)
        torch.testing.assert_close(got[key], per_sample.mean())
    with pytest.raises(ValueError, match="'dense'"):
        L.reconstruction_losses({"dense": pred["dense"]}, {"dense": target["dense"][:, :2]})


def test_actor_objectives_and_critic_loss():
    gen = torch.Generator().manual_seed(6)
    returns = torch.randn(4, 5, generator=gen, requires_grad=True)
    baseline = torch.randn(4, 5, generator=gen)
    log_probs = torch.randn(4, 5, generator=gen, requires_grad=True)
    dyn = L.actor_objective(returns, baseline, log_probs, "dynamics", 0.1)
    torch.testing.assert_close(dyn, returns)
    rf = L.actor_objective(returns, baseline, log_probs, "reinforce", 0.1)
    torch.testing.assert_close(rf, log_probs * (returns - baseline))
    (grad_returns,) = torch.autograd.grad(rf.sum(), returns, allow_unused=True)
    assert grad_returns is None  # the advantage is a stop-gradient
    both = L.actor_objective(returns, baseline, log_probs, "both", 0.25)
    torch.testing.assert_close(both, 0.25 * returns + 0.75 * rf)
    with pytest.raises(ValueError, match="actor_grad"):
        L.actor_objective(returns, baseline, log_probs, "ppo", 0.1)
    weights = torch.rand(4, 5, generator=gen)
    entropy = torch.rand(4, 5, generator=gen)
    torch.testing.assert_close(
        L.actor_loss(dyn, entropy, weights, 0.01), -(weights * (dyn + 0.01 * entropy)).mean()
    )
    values = torch.randn(4, 5, generator=gen, requires_grad=True)
    loss = L.critic_loss(values, returns, weights)
    torch.testing.assert_close(loss, (weights * 0.5 * (values - returns) ** 2).mean())
    grad_values, grad_returns = torch.autograd.grad(loss, (values, returns), allow_unused=True)
    assert grad_returns is None and torch.count_nonzero(grad_values) > 0
