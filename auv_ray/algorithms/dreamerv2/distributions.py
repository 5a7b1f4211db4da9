"""Action and latent distributions used by DreamerV2 (official code, `common/dists.py`).

* :class:`OneHotStraightThrough` — categorical over the last axis whose samples are one-hot vectors
  with straight-through gradients, ``sample = onehot + probs − sg(probs)`` (DreamerV2 paper §2.1,
  Algorithm 1). Used for the 32×32 discrete latents and for discrete actions.
* :class:`TruncatedNormalActor` — DreamerV2's continuous-action distribution (``trunc_normal``):
  a Normal truncated to [−1, 1] with ``loc = tanh(raw_loc)`` and
  ``scale = 2·sigmoid(raw_scale / 2) + min_std``; reparameterised samples clipped to
  [−1 + 1e−6, 1 − 1e−6] with a straight-through gradient. Independent over the action dimensions.

Every random draw takes an explicit ``torch.Generator`` so that the same seed gives the same result.
"""

from __future__ import annotations

import functools
import math

import torch
import torch.nn.functional as F

_LOG_SQRT_2PI = 0.5 * math.log(2.0 * math.pi)
_CLIP_EPS = 1e-6


class OneHotStraightThrough:
    """Categorical over the last axis of ``logits`` with one-hot straight-through samples.

    Args:
        logits: unnormalised log-probabilities ``[..., classes]``.
    """

    def __init__(self, logits: torch.Tensor):
        self.logits = logits
        self.probs = categorical_probs(logits)

    @functools.cached_property
    def log_probs(self) -> torch.Tensor:
        """Log-probabilities ``[..., classes]`` (on first use: sampling needs none)."""
        return F.log_softmax(self.logits, dim=-1)

    def sample(
        self, generator: torch.Generator | None = None, dtype: torch.dtype | None = None
    ) -> torch.Tensor:
        """One-hot sample whose gradient is the gradient of ``probs`` (straight-through).

        ``dtype`` is the sample's dtype (default: that of ``probs``); a one-hot vector is exact
        in any float dtype, so a bfloat16 sample is the same value without a cast.

        Drawn by inverse CDF: one uniform per categorical, scaled to the total mass of the
        cumulative sum, so float rounding in the sum never selects a class of zero probability.
        One uniform per categorical instead of one per class (Gumbel-max): about a third of the
        time for 16 classes.
        """
        return self._straight_through(sample_index(self.probs.detach(), generator), dtype)

    def mode(self, dtype: torch.dtype | None = None) -> torch.Tensor:
        """One-hot of the most likely class, with a straight-through gradient (official code)."""
        return self._straight_through(torch.argmax(self.logits.detach(), dim=-1), dtype)

    def _straight_through(self, index: torch.Tensor, dtype: torch.dtype | None) -> torch.Tensor:
        return _OneHotStraightThroughFn.apply(self.probs, index, dtype or self.probs.dtype)

    def log_prob(self, one_hot: torch.Tensor) -> torch.Tensor:
        """Log-probability of one-hot values ``[..., classes]``; returns ``[...]``."""
        return (one_hot * self.log_probs).sum(-1)

    def entropy(self) -> torch.Tensor:
        """Entropy ``[...]`` in nats."""
        return -(self.probs * self.log_probs).sum(-1)


#: Categoricals of at least this many classes take their probabilities from ``softmax``. On CPU,
#: softmax's forward and backward take 0.51 ms against 0.75 ms for ``exp(log_softmax)`` at
#: ``[800, 16, 16]``; for fewer classes (nano's 4) ``exp(log_softmax)`` is the faster one. Equal to
#: float rounding.
_SOFTMAX_CLASSES = 16


def categorical_probs(logits: torch.Tensor) -> torch.Tensor:
    """Probabilities over the last axis, computed as :class:`OneHotStraightThrough` does."""
    if logits.shape[-1] >= _SOFTMAX_CLASSES:
        return F.softmax(logits, dim=-1)
    return F.log_softmax(logits, dim=-1).exp()


def sample_index(probs: torch.Tensor, generator: torch.Generator | None) -> torch.Tensor:
    """Class index ``[...]`` (int64) drawn from ``probs`` ``[..., classes]`` by inverse CDF (see
    :meth:`OneHotStraightThrough.sample`); no gradient."""
    cdf = probs.cumsum(-1)
    uniform = torch.rand(
        cdf.shape[:-1] + (1,), generator=generator, device=cdf.device, dtype=cdf.dtype
    ).mul_(cdf[..., -1:])
    return _count_at_most(cdf, uniform)


def one_hot(index: torch.Tensor, shape: torch.Size, dtype: torch.dtype) -> torch.Tensor:
    """One-hot vectors of ``shape`` ``[..., classes]`` in ``dtype``, with the 1 at ``index``."""
    size, classes = index.numel() * shape[-1], shape[-1]
    if size < _LARGE_SAMPLE:
        return torch.zeros(shape, dtype=dtype, device=index.device).scatter_(
            -1, index.unsqueeze(-1), 1.0
        )
    # A 1 at each row's flat offset plus its index: one fill of a flat buffer, about a third
    # of the time of a scatter along the last axis (a sixth in bfloat16).
    flat_index = index.flatten() + torch.arange(0, size, classes, device=index.device)
    flat = torch.zeros(size, dtype=dtype, device=index.device)
    return flat.index_fill_(0, flat_index, 1.0).view(shape)


#: Samples of at least this many elements (``[..., classes]``) take the count and the one-hot
#: construction that are faster on large tensors; below it, the plain versions' fewer operations
#: cost less. Both give the same values.
_LARGE_SAMPLE = 32_768


def _count_at_most(cdf: torch.Tensor, uniform: torch.Tensor) -> torch.Tensor:
    """Index ``[...]`` (int64) sampled by inverse CDF: the number of classes whose cumulative
    mass is at most ``uniform``, clamped to the last class (u rounding up onto the total)."""
    classes = cdf.shape[-1]
    flags = cdf <= uniform
    if flags.numel() >= _LARGE_SAMPLE and classes <= 255:
        # Counted in bytes: a bool sum would first widen every flag to int64.
        index = flags.view(torch.uint8).sum(-1, dtype=torch.uint8).clamp_(max=classes - 1)
        return index.long()
    return flags.sum(-1).clamp_(max=classes - 1)


class _OneHotStraightThroughFn(torch.autograd.Function):
    """``one_hot(index) + probs − sg(probs)`` in one op: the forward value is exactly the one-hot
    vector (in ``dtype``) and the gradient passes to ``probs`` unchanged (in its dtype)."""

    @staticmethod
    def forward(ctx, probs: torch.Tensor, index: torch.Tensor, dtype: torch.dtype) -> torch.Tensor:
        ctx.probs_dtype = probs.dtype
        return one_hot(index, probs.shape, dtype)

    @staticmethod
    def backward(ctx, grad: torch.Tensor):
        return grad.to(ctx.probs_dtype), None, None


def categorical_kl(lhs_logits: torch.Tensor, rhs_logits: torch.Tensor) -> torch.Tensor:
    """KL(lhs ‖ rhs) of categoricals over the last axis, summed over the latent axis before it.

    Args:
        lhs_logits, rhs_logits: ``[..., stoch, classes]``.
    Returns:
        ``[...]``: KL of Independent(OneHotCategorical, 1) distributions (summed over ``stoch``).
    """
    lhs_log_probs = F.log_softmax(lhs_logits, dim=-1)
    rhs_log_probs = F.log_softmax(rhs_logits, dim=-1)
    return (lhs_log_probs.exp() * (lhs_log_probs - rhs_log_probs)).sum((-2, -1))


def _normal_cdf(x: torch.Tensor) -> torch.Tensor:
    return torch.special.ndtr(x)


class TruncatedNormalActor:
    """Normal truncated to [−1, 1], independent over the last (action) axis.

    Args:
        raw: actor-network output ``[..., 2·action_dim]``: first half the raw location, second half
            the raw scale.
        min_std: lower bound added to the scale (official ``min_std = 0.1``).
        init_std: offset added to the raw scale before the sigmoid (official ``init_std = 0``).
    """

    low = -1.0
    high = 1.0

    def __init__(self, raw: torch.Tensor, min_std: float = 0.1, init_std: float = 0.0):
        raw_loc, raw_scale = raw.chunk(2, dim=-1)
        self.loc = torch.tanh(raw_loc)
        self.scale = 2.0 * torch.sigmoid((raw_scale + init_std) / 2.0) + min_std
        self._alpha = (self.low - self.loc) / self.scale
        self._beta = (self.high - self.loc) / self.scale
        self._cdf_alpha = _normal_cdf(self._alpha)
        self._z = (_normal_cdf(self._beta) - self._cdf_alpha).clamp_min(1e-8)

    def sample(self, generator: torch.Generator | None = None) -> torch.Tensor:
        """Reparameterised sample by inverse CDF, clipped inside (−1, 1) with straight-through."""
        uniform = torch.rand(
            self.loc.shape, generator=generator, device=self.loc.device, dtype=self.loc.dtype
        )
        u = (self._cdf_alpha + uniform * self._z).clamp(1e-7, 1.0 - 1e-7)
        value = self.loc + self.scale * torch.special.ndtri(u)
        clipped = value.clamp(self.low + _CLIP_EPS, self.high - _CLIP_EPS)
        return clipped.detach() + (value - value.detach())

    def mode(self) -> torch.Tensor:
        """Most likely action: the location (always inside [−1, 1] because of the tanh)."""
        return self.loc

    def log_prob(self, value: torch.Tensor) -> torch.Tensor:
        """Log-density summed over the action axis; returns ``[...]``."""
        standard = (value - self.loc) / self.scale
        log_density = -0.5 * standard.square() - _LOG_SQRT_2PI - self.scale.log() - self._z.log()
        return log_density.sum(-1)

    def entropy(self) -> torch.Tensor:
        """Analytic entropy summed over the action axis; returns ``[...]``."""
        return self.entropy_per_dim().sum(-1)

    def entropy_per_dim(self) -> torch.Tensor:
        """Analytic entropy of each action dimension; returns ``[..., action_dim]``.

        A dimension whose location sits at a bound with the scale at ``min_std`` 0.1 has
        entropy ≈ −1.58 nats: the signature of a saturated actor.
        """
        pdf_alpha = torch.exp(-0.5 * self._alpha.square()) / math.sqrt(2.0 * math.pi)
        pdf_beta = torch.exp(-0.5 * self._beta.square()) / math.sqrt(2.0 * math.pi)
        per_dim = (
            _LOG_SQRT_2PI
            + 0.5
            + self.scale.log()
            + self._z.log()
            + (self._alpha * pdf_alpha - self._beta * pdf_beta) / (2.0 * self._z)
        )
        return per_dim
