"""Recurrent state-space model with discrete latents (official ``common/nets.py::EnsembleRSSM``).

State: ``h`` ``[N, deter]`` (GRU state), ``z`` ``[N, stoch·classes]`` (flattened one-hot sample).
Feature = concat(h, z).

* img_step (prior): x = ELU(Linear(concat(z_{t−1}, a_{t−1}))); h_t = GRU(x, h_{t−1});
  prior logits = Linear(ELU(Linear(h_t))).
* obs_step (posterior): prev h, z, a multiplied by (1 − is_first) (reset to the zero initial state),
  then img_step, then posterior logits = Linear(ELU(Linear(concat(h_t, embed_t)))). The posterior
  conditions on the *current* h_t (the thesis eq. 2.22 writes h_{t−1}; the code uses h_t).
* GRU cell: one Linear(3·deter) on concat(x, h) followed by LayerNorm, update bias −1.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from auv_ray.algorithms.dreamerv2.autocast import autocast_dtype, autocast_input
from auv_ray.algorithms.dreamerv2.distributions import OneHotStraightThrough
from auv_ray.algorithms.dreamerv2.networks.posterior_scan import (
    ScanShape,
    ScanWeights,
    posterior_scan,
)


class LayerNormGRUCell(nn.Module):
    """DreamerV2's GRU cell: ``parts = LayerNorm(W·[x, h] + b)``; reset, cand, update = split(parts).

    ``cand = tanh(σ(reset)·cand)``, ``update = σ(update − 1)``, ``h' = update·cand + (1 − update)·h``
    (computed as one ``lerp(h, cand, update)``). LayerNorm epsilon 1e-3 as Keras. The update
    bias −1 is added to the norm's shift β for the update part (``LayerNorm`` ends with ``+ β``, so
    this is the same sum in another order, and β's gradient is the same).
    """

    norm_shift: torch.Tensor  # a buffer

    def __init__(self, input_dim: int, deter: int, update_bias: float = -1.0):
        super().__init__()
        self.deter = deter
        self.linear = nn.Linear(input_dim + deter, 3 * deter)
        self.norm = nn.LayerNorm(3 * deter, eps=1e-3)
        self.update_bias = update_bias
        # Not a parameter and not saved: the shift follows from ``update_bias``.
        shift = torch.zeros(3 * deter)
        shift[2 * deter :] = update_bias
        self.register_buffer("norm_shift", shift, persistent=False)

    def forward(
        self,
        x: torch.Tensor,
        h: torch.Tensor,
        h_input: torch.Tensor | None = None,
    ) -> torch.Tensor:
        """``h'`` from input ``x`` and state ``h``; ``h_input``, if given, is h already in x's
        dtype (a cast shared with h's other readers). The posterior scan runs the same
        operations in ``networks/posterior_scan.py``."""
        # Under bfloat16 autocast the product runs in bfloat16 and the norm and the gates in
        # float32, so h stays float32 (in float32 both casts are no-ops).
        h_input = h.to(x.dtype) if h_input is None else h_input
        norm = self.norm
        parts = F.layer_norm(
            self.linear(torch.cat([x, h_input], dim=-1)).float(),
            norm.normalized_shape,
            norm.weight,
            norm.bias + self.norm_shift,
            norm.eps,
        )
        reset, cand, update = parts.split(self.deter, dim=-1)
        cand = torch.tanh(torch.sigmoid(reset) * cand)
        return torch.lerp(h, cand, torch.sigmoid(update))


class RSSM(nn.Module):
    """DreamerV2 RSSM with ``stoch`` categorical latents of ``classes`` classes each."""

    def __init__(
        self, embed_dim: int, action_dim: int, deter: int, hidden: int, stoch: int, classes: int
    ):
        super().__init__()
        self.embed_dim = embed_dim
        self.action_dim = action_dim
        self.deter = deter
        self.stoch = stoch
        self.classes = classes
        self.stoch_dim = stoch * classes
        self.feature_dim = deter + self.stoch_dim
        self.img_in = nn.Linear(self.stoch_dim + action_dim, hidden)
        self.gru = LayerNormGRUCell(hidden, deter)
        self.img_out = nn.Linear(deter, hidden)
        self.img_dist = nn.Linear(hidden, self.stoch_dim)
        self.obs_out = nn.Linear(deter + embed_dim, hidden)
        self.obs_dist = nn.Linear(hidden, self.stoch_dim)

    def initial_state(self, batch_size: int, device=None) -> dict[str, torch.Tensor]:
        """All-zeros state (official V2; no learned initial state)."""
        return {
            "h": torch.zeros(batch_size, self.deter, device=device),
            "z": torch.zeros(batch_size, self.stoch_dim, device=device),
        }

    @staticmethod
    def features(h: torch.Tensor, z_flat: torch.Tensor) -> torch.Tensor:
        """concat(h, flat z) ``[..., deter + stoch·classes]``."""
        return torch.cat([h, z_flat], dim=-1)

    def sample_latent(
        self, logits_flat: torch.Tensor, sample: bool, generator: torch.Generator | None
    ) -> torch.Tensor:
        """Straight-through one-hot latent ``[N, stoch·classes]`` from flat logits, in the
        autocast dtype under autocast (the products read it so; one-hot values are exact)."""
        dist = OneHotStraightThrough(logits_flat.unflatten(-1, (self.stoch, self.classes)))
        dtype = autocast_dtype(logits_flat.device)
        z = dist.sample(generator, dtype) if sample else dist.mode(dtype)
        return z.flatten(-2)

    def prior_logits(self, h: torch.Tensor) -> torch.Tensor:
        """Flat prior logits ``[..., stoch·classes]`` (float32) from h_t."""
        return self.img_dist(F.elu(self.img_out(h))).float()

    def img_step(
        self,
        state: dict[str, torch.Tensor],
        prev_action: torch.Tensor,
        sample: bool = True,
        generator: torch.Generator | None = None,
    ) -> dict[str, torch.Tensor]:
        """One prior step: returns ``{"h", "h_input", "z", "logits"}`` (logits flat
        ``[N, stoch·classes]``).

        ``h`` is float32; ``h_input`` is h in the dtype the products read it in (h itself
        without autocast). Under autocast, h is cast once per step for its three readers (the
        prior, the features and the next step's GRU), so their gradients sum in that dtype, as
        autocast's own cached weight casts do. A state without ``h_input`` is cast here.
        """
        z = state["z"]
        x = F.elu(self.img_in(torch.cat([z, prev_action.to(z.dtype)], dim=-1)))
        h = self.gru(x, state["h"], state.get("h_input"))
        h_input = autocast_input(h)
        logits = self.prior_logits(h_input)
        z = self.sample_latent(logits, sample, generator)
        return {"h": h, "h_input": h_input, "z": z, "logits": logits}

    def obs_step(
        self,
        state: dict[str, torch.Tensor],
        prev_action: torch.Tensor,
        embed: torch.Tensor,
        is_first: torch.Tensor,
        sample: bool = True,
        generator: torch.Generator | None = None,
    ) -> tuple[dict[str, torch.Tensor], dict[str, torch.Tensor]]:
        """One posterior step with reset; returns ``(posterior, prior)`` state dicts."""
        keep = (1.0 - is_first.to(embed.dtype)).unsqueeze(-1)
        state = {"h": state["h"] * keep, "z": state["z"] * keep}
        prior = self.img_step(state, prev_action * keep, sample, generator)
        logits = self.obs_dist(F.elu(self.obs_out(torch.cat([prior["h"], embed], dim=-1)))).float()
        post = {
            "h": prior["h"],
            "z": self.sample_latent(logits, sample, generator),
            "logits": logits,
        }
        return post, prior

    def observe(
        self,
        embed_B_L: torch.Tensor,
        prev_actions_B_L: torch.Tensor,
        is_first_B_L: torch.Tensor,
        state: dict[str, torch.Tensor] | None = None,
        sample: bool = True,
        generator: torch.Generator | None = None,
    ) -> dict[str, torch.Tensor]:
        """Posterior scan over L; returns h ``[B, L, deter]``, z ``[B, L, stoch·classes]``,
        ``post_logits`` / ``prior_logits`` ``[B, L, stoch·classes]``.

        Mathematically identical to L calls of :meth:`obs_step`; the parts of the input layers
        that depend only on known inputs (embed, actions) are computed for all steps at once, and
        the prior logits (a function of h only) after the scan. Under bfloat16 autocast those
        batched products take bfloat16; the step-by-step recurrence stays in float32.
        """
        batch, length = embed_B_L.shape[:2]
        if state is None:
            state = self.initial_state(batch, embed_B_L.device)
        keep_B_L = (1.0 - is_first_B_L.to(embed_B_L.dtype)).unsqueeze(-1)
        actions_B_L = prev_actions_B_L * keep_B_L
        stoch_dim = self.stoch_dim
        w_img_in = self.img_in.weight
        action_in_B_L = F.linear(actions_B_L, w_img_in[:, stoch_dim:], self.img_in.bias)
        w_obs_out = self.obs_out.weight
        embed_in_B_L = F.linear(embed_B_L, w_obs_out[:, self.deter :], self.obs_out.bias)
        # The reset multiply only at steps where some row starts (×1 changes nothing).
        resets = is_first_B_L.detach().bool().any(0).tolist()
        weights = ScanWeights(
            img_z=w_img_in[:, :stoch_dim],
            gru=self.gru.linear.weight,
            gru_bias=self.gru.linear.bias,
            norm_weight=self.gru.norm.weight,
            norm_shift=self.gru.norm.bias + self.gru.norm_shift,
            obs_h=w_obs_out[:, : self.deter],
            obs_dist=self.obs_dist.weight,
            obs_dist_bias=self.obs_dist.bias,
        )
        shape = ScanShape(self.deter, self.stoch, self.classes, self.gru.norm.eps, sample)
        # Each step's products have only B rows, where the casts of bfloat16 autocast cost more
        # than they save: the scan runs in float32 (autocast off; no-op without autocast).
        with torch.autocast(embed_B_L.device.type, enabled=False):
            h_B_L, z_B_L, post_logits_B_L = posterior_scan(
                weights,
                shape,
                action_in_B_L.float(),
                embed_in_B_L.float(),
                keep_B_L.float(),
                resets,
                state["h"].float(),
                state["z"].float(),
                generator,
            )
        return {
            "h": h_B_L,
            "z": z_B_L,
            "post_logits": post_logits_B_L,
            "prior_logits": self.prior_logits(h_B_L),
        }
