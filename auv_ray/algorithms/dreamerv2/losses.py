"""DreamerV2 losses as pure functions (Hafner et al., "Mastering Atari with Discrete World Models",
ICLR 2021; official code danijar/dreamerv2 @07d906e, `agent.py`, `common/nets.py`,
`common/other.py`).

Every function takes explicit tensors and returns tensors; none owns parameters. Equation numbers
refer to the DreamerV2 paper. The thesis' versions of eqs. 2.22 and 2.29–2.31 contain errors (the
λ-return bootstraps with v(ẑ_{t+1}), not v(ẑ_H); the actor/critic labels are swapped); the code
here follows the official implementation.
"""

from __future__ import annotations

import torch

from auv_ray.algorithms.dreamerv2.distributions import categorical_kl


def lambda_returns(
    rewards: torch.Tensor,
    values: torch.Tensor,
    discounts: torch.Tensor,
    bootstrap: torch.Tensor,
    lambda_: float,
) -> torch.Tensor:
    """TD(λ) returns over the last axis (paper eq. 4, official `common/other.py::lambda_return`).

    ``R_t = rewards_t + discounts_t · ((1 − λ) · values_{t+1} + λ · R_{t+1})`` for t = 0..T−1, where
    ``values_T = R_T = bootstrap``: no reward is added at the horizon (danijar/dreamerv2#25).

    Args:
        rewards: ``[..., T]`` reward r_t predicted at state s_t.
        values: ``[..., T]`` v(s_t) for t = 0..T−1.
        discounts: ``[..., T]`` discount d_t predicted at s_t (γ already folded in).
        bootstrap: ``[...]`` v(s_T).
        lambda_: λ in [0, 1].
    Returns:
        ``[..., T]`` λ-returns R_0..R_{T−1}.
    """
    if not 0.0 <= lambda_ <= 1.0:
        raise ValueError(f"lambda_ must lie in [0, 1], got {lambda_}")
    if rewards.shape != values.shape or rewards.shape != discounts.shape:
        raise ValueError(
            f"rewards {tuple(rewards.shape)}, values {tuple(values.shape)} and discounts "
            f"{tuple(discounts.shape)} must have the same shape [..., T]"
        )
    if bootstrap.shape != rewards.shape[:-1]:
        raise ValueError(
            f"bootstrap must have shape {tuple(rewards.shape[:-1])} (rewards without T), "
            f"got {tuple(bootstrap.shape)}"
        )
    next_values = torch.cat([values[..., 1:], bootstrap.unsqueeze(-1)], dim=-1)
    inputs = rewards + discounts * (1.0 - lambda_) * next_values
    returns = []
    running = bootstrap
    for t in reversed(range(rewards.shape[-1])):
        running = inputs[..., t] + discounts[..., t] * lambda_ * running
        returns.append(running)
    return torch.stack(returns[::-1], dim=-1)


def kl_balanced_loss(
    post_logits: torch.Tensor,
    prior_logits: torch.Tensor,
    balance: float = 0.8,
    free_nats: float = 1.0,
    free_avg: bool = True,
) -> tuple[torch.Tensor, torch.Tensor]:
    """KL balancing (paper eq. 2 and Algorithm 2; official `EnsembleRSSM.kl_loss`, forward=False).

    ``loss = balance · max(mean KL(sg(q) ‖ p), free)
    + (1 − balance) · max(mean KL(q ‖ sg(p)), free)``
    so the prior p is trained towards the posterior q with weight ``balance`` and the posterior is
    regularised towards the prior with ``1 − balance``. KL is summed over the latent variables;
    with ``free_avg`` it is averaged over all leading dims before the free-nats clamp (so the
    gradient of a term is exactly zero while its mean is below ``free_nats``), otherwise the clamp
    is applied per element and then averaged.

    Args:
        post_logits, prior_logits: ``[..., stoch, classes]``.
    Returns:
        ``(loss, kl)``: scalar loss and the detached scalar mean KL(q ‖ p) (for logging).
    """
    if not 0.0 <= balance <= 1.0:
        raise ValueError(f"kl balance must lie in [0, 1], got {balance}")
    if post_logits.shape != prior_logits.shape or post_logits.dim() < 3:
        raise ValueError(
            "post_logits and prior_logits must have the same shape [..., stoch, classes], got "
            f"{tuple(post_logits.shape)} and {tuple(prior_logits.shape)}"
        )
    kl_train_prior = categorical_kl(post_logits.detach(), prior_logits)
    kl_train_post = categorical_kl(post_logits, prior_logits.detach())
    free = torch.as_tensor(free_nats, dtype=kl_train_prior.dtype, device=kl_train_prior.device)
    if free_avg:
        loss_prior = torch.maximum(kl_train_prior.mean(), free)
        loss_post = torch.maximum(kl_train_post.mean(), free)
    else:
        loss_prior = torch.maximum(kl_train_prior, free).mean()
        loss_post = torch.maximum(kl_train_post, free).mean()
    loss = balance * loss_prior + (1.0 - balance) * loss_post
    return loss, kl_train_prior.detach().mean()


def unit_normal_nll(
    prediction: torch.Tensor, target: torch.Tensor, event_dims: int
) -> torch.Tensor:
    """−log N(target; prediction, 1) up to its constant, summed over the last ``event_dims`` axes.

    This is the official ``mse`` distribution (DistLayer 'mse'): ½·squared error per element.
    Returns the per-sample NLL with the event axes removed.
    """
    if prediction.shape != target.shape:
        raise ValueError(
            f"prediction {tuple(prediction.shape)} and target {tuple(target.shape)} must match"
        )
    squared = 0.5 * (prediction - target).square()
    if event_dims == 0:
        return squared
    return squared.sum(dim=tuple(range(-event_dims, 0)))


def reconstruction_losses(
    predictions: dict[str, torch.Tensor], targets: dict[str, torch.Tensor]
) -> dict[str, torch.Tensor]:
    """Per-key unit-variance Normal NLL (½·SSE over each sample's event dims, constant dropped),
    averaged over the leading sample axis; all tensors ``[N, ...event]``."""
    out = {}
    for key, prediction in predictions.items():
        target = targets[key]
        if prediction.shape != target.shape:
            raise ValueError(
                f"prediction {tuple(prediction.shape)} and target {tuple(target.shape)} for "
                f"{key!r} must match"
            )
        sse = torch.nn.functional.mse_loss(prediction, target, reduction="sum")
        out[key] = 0.5 * sse / prediction.shape[0]
    return out


def transform_rewards(rewards: torch.Tensor, transform: str) -> torch.Tensor:
    """Reward squashing for the reward-head targets (official ``clip_rewards``; thesis eq. 3.14)."""
    if transform == "tanh":
        return torch.tanh(rewards)
    if transform == "identity":
        return rewards
    raise ValueError(f"reward_transform must be 'tanh' or 'identity', got {transform!r}")


def reward_loss(predicted_rewards: torch.Tensor, target_rewards: torch.Tensor) -> torch.Tensor:
    """Reward head NLL, Normal(pred, 1): mean over all elements."""
    return unit_normal_nll(predicted_rewards, target_rewards, event_dims=0).mean()


def continue_targets(is_terminated: torch.Tensor, gamma: float) -> torch.Tensor:
    """Soft Bernoulli target γ·(1 − terminated) (official ``WorldModel.preprocess``).

    Truncation never counts as terminal, so a truncated step has target γ.
    """
    return gamma * (1.0 - is_terminated.to(torch.float32))


def continue_loss(continue_logits: torch.Tensor, targets: torch.Tensor) -> torch.Tensor:
    """Bernoulli NLL of soft targets under Bernoulli(logits), mean over all elements."""
    return torch.nn.functional.binary_cross_entropy_with_logits(continue_logits, targets)


def imagination_weights(discounts: torch.Tensor) -> torch.Tensor:
    """Loss weights of an imagined trajectory: ``cumprod([1, disc_0, …, disc_{H−1}])``.

    Args:
        discounts: ``[N, H+1]`` discounts at s_0..s_H, with disc_0 already replaced by the real
            γ·(1 − is_terminated) of the start state.
    Returns:
        ``[N, H+1]`` weights w_0..w_H; w_0 = 1 and w_t = ∏_{k<t} disc_k. A terminal start state
        therefore zeroes every later weight.
    """
    ones = torch.ones_like(discounts[..., :1])
    return torch.cumprod(torch.cat([ones, discounts[..., :-1]], dim=-1), dim=-1)


def critic_loss(values: torch.Tensor, targets: torch.Tensor, weights: torch.Tensor) -> torch.Tensor:
    """Critic regression, −mean(sg(w_t)·log N(sg(R_t); v(s_t), 1)) up to a constant.

    Args:
        values: ``[N, H]`` v(s_t) for t = 0..H−1.
        targets: ``[N, H]`` λ-returns R_t (stop-gradient applied here).
        weights: ``[N, H]`` w_t (stop-gradient applied here).
    """
    return (weights.detach() * 0.5 * (values - targets.detach()).square()).mean()


def actor_objective(
    returns: torch.Tensor,
    baseline: torch.Tensor,
    log_probs: torch.Tensor,
    actor_grad: str,
    mix: float,
) -> torch.Tensor:
    """Per-step actor objective (official ``ActorCritic.actor_loss``; paper eq. 6).

    Args:
        returns: ``[N, H−1]`` λ-returns R_{t+1} for t = 0..H−2 (gradient kept for ``dynamics``).
        baseline: ``[N, H−1]`` slow-critic values v'(s_t).
        log_probs: ``[N, H−1]`` log π(sg(a_t) | sg(s_t)).
        actor_grad: ``dynamics`` (obj = R_{t+1}, backprop through the world model), ``reinforce``
            (obj = log π · sg(R_{t+1} − v'(s_t)), danijar/dreamerv2#60) or ``both``
            (obj = mix·dynamics + (1 − mix)·reinforce; ``mix`` is the dynamics weight, ρ = 1 − mix).
    """
    if actor_grad == "dynamics":
        return returns
    advantage = (returns - baseline).detach()
    reinforce = log_probs * advantage
    if actor_grad == "reinforce":
        return reinforce
    if actor_grad == "both":
        if not 0.0 <= mix <= 1.0:
            raise ValueError(f"actor_grad_mix must lie in [0, 1], got {mix}")
        return mix * returns + (1.0 - mix) * reinforce
    raise ValueError(f"actor_grad must be 'dynamics', 'reinforce' or 'both', got {actor_grad!r}")


def actor_loss(
    objective: torch.Tensor, entropy: torch.Tensor, weights: torch.Tensor, entropy_scale: float
) -> torch.Tensor:
    """``−mean(sg(w_t) · (obj_t + η·H[π_t]))`` over t = 0..H−2 (all inputs ``[N, H−1]``)."""
    return -(weights.detach() * (objective + entropy_scale * entropy)).mean()


def return_percentile_range(
    returns: torch.Tensor, low: float = 0.05, high: float = 0.95
) -> torch.Tensor:
    """Spread ``P_high − P_low`` of the (detached) λ-returns over all their elements.

    DreamerV3's return normalisation (Hafner et al. 2023, eq. 7; official ``retnorm: perc``,
    5th and 95th percentiles) tracks an EMA of this range and divides the actor's return signal
    by ``max(limit, EMA)``; it is not part of DreamerV2 and is off by default here.
    """
    if not 0.0 <= low < high <= 1.0:
        raise ValueError(f"percentiles must satisfy 0 <= low < high <= 1, got {low}, {high}")
    flat = returns.detach().flatten().float()
    quantiles = torch.quantile(flat, torch.tensor([low, high], device=flat.device))
    return quantiles[1] - quantiles[0]


def normalised_returns(
    returns: torch.Tensor, baseline: torch.Tensor, scale: torch.Tensor
) -> tuple[torch.Tensor, torch.Tensor]:
    """Returns and baseline divided by the (detached) normalisation scale ``max(limit, EMA)``.

    Dividing both keeps the REINFORCE advantage ``(R − v')/scale`` and scales the dynamics
    objective's gradient by ``1/scale``, so the entropy bonus keeps its weight however large the
    returns grow.
    """
    scale = scale.detach()
    return returns / scale, baseline / scale
