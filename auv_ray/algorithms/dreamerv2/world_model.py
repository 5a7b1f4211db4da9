"""DreamerV2 world model: encoder, RSSM, decoder, reward and continue heads (official
``agent.py::WorldModel``).

All sequence inputs are batch-major ``[B, L, ...]``. :meth:`WorldModel.observe` rejects input
without a time axis instead of silently adding one (the old RLlib Dreamer unsqueezed 2-D input and
trained B·L one-step sequences).
"""

from __future__ import annotations

from collections.abc import Callable
from contextlib import contextmanager

import torch
from torch import nn
from torch.profiler import record_function

from auv_ray.algorithms.dreamerv2.autocast import autocast_input, frozen_weights_cast
from auv_ray.algorithms.dreamerv2.model_sizes import ModelSize
from auv_ray.algorithms.dreamerv2.networks.decoder import MultiDecoder
from auv_ray.algorithms.dreamerv2.networks.encoder import MultiEncoder
from auv_ray.algorithms.dreamerv2.networks.heads import ScalarHead
from auv_ray.algorithms.dreamerv2.networks.rssm import RSSM

Policy = Callable[[torch.Tensor], tuple[torch.Tensor, torch.Tensor]]


@contextmanager
def frozen(module: nn.Module):
    """Temporarily stop ``module``'s parameters from requiring gradients.

    Operations recorded inside still pass gradients through to their other inputs (e.g. the
    actor's actions when backpropagating through the dynamics), but the parameters get none.
    """
    params = [p for p in module.parameters() if p.requires_grad]
    for p in params:
        p.requires_grad_(False)
    try:
        yield
    finally:
        for p in params:
            p.requires_grad_(True)


class WorldModel(nn.Module):
    """Encoder + RSSM + decoder + reward head + continue head.

    Args:
        obs_shapes: observation key → shape (1-D vectors, 2-D rangefinders, 3-D HWC images).
        action_dim: size of the (one-hot or continuous) action vector.
        size: network sizes.
    """

    def __init__(self, obs_shapes: dict[str, tuple[int, ...]], action_dim: int, size: ModelSize):
        super().__init__()
        self.obs_shapes = {k: tuple(int(d) for d in v) for k, v in obs_shapes.items()}
        self.action_dim = action_dim
        self.encoder = MultiEncoder(
            self.obs_shapes, size.cnn_depth, size.mlp_units, size.mlp_layers, size.ray_depth
        )
        self.rssm = RSSM(
            self.encoder.embed_dim, action_dim, size.deter, size.hidden, size.stoch, size.classes
        )
        feature_dim = self.rssm.feature_dim
        self.decoder = MultiDecoder(
            feature_dim, self.obs_shapes, size.cnn_depth, size.mlp_units, size.mlp_layers
        )
        self.reward_head = ScalarHead(feature_dim, size.head_units, size.head_layers)
        self.continue_head = ScalarHead(feature_dim, size.head_units, size.head_layers)

    @property
    def feature_dim(self) -> int:
        return self.rssm.feature_dim

    def initial_state(self, batch_size: int, device=None) -> dict[str, torch.Tensor]:
        return self.rssm.initial_state(batch_size, device)

    def _check_sequence(
        self, obs: dict[str, torch.Tensor], prev_actions: torch.Tensor, is_first: torch.Tensor
    ) -> tuple[int, int]:
        if set(obs) != set(self.obs_shapes):
            raise ValueError(
                f"observation keys {sorted(obs)} do not match the model's {sorted(self.obs_shapes)}"
            )
        if is_first.dim() != 2:
            raise ValueError(
                f"is_first must be [B, L], got shape {tuple(is_first.shape)}; the sequence model "
                "needs a time axis (2-D input is not unsqueezed)"
            )
        batch, length = is_first.shape
        for key, shape in self.obs_shapes.items():
            got = tuple(obs[key].shape)
            if got != (batch, length, *shape):
                raise ValueError(
                    f"observation {key!r} must be [B, L, {', '.join(map(str, shape))}] = "
                    f"{(batch, length, *shape)} to match is_first, got {got}"
                )
        if tuple(prev_actions.shape) != (batch, length, self.action_dim):
            raise ValueError(
                f"prev_actions must be [B, L, A] = {(batch, length, self.action_dim)}, got "
                f"{tuple(prev_actions.shape)}"
            )
        return batch, length

    def preprocess(
        self, obs: dict[str, torch.Tensor], prev_actions: torch.Tensor, is_first: torch.Tensor
    ) -> dict[str, torch.Tensor]:
        """Validate a ``[B, L]`` sequence and return the flat ``[B·L, ...]`` network inputs
        (images float NCHW in [−0.5, 0.5], vectors float); they are also the decoder targets."""
        self._check_sequence(obs, prev_actions, is_first)
        return self.encoder.preprocess({key: value.flatten(0, 1) for key, value in obs.items()})

    def observe(
        self,
        obs: dict[str, torch.Tensor],
        prev_actions: torch.Tensor,
        is_first: torch.Tensor,
        state: dict[str, torch.Tensor] | None = None,
        sample: bool = True,
        generator: torch.Generator | None = None,
    ) -> dict[str, torch.Tensor]:
        """Posterior over a ``[B, L]`` sequence.

        Args:
            obs: key → ``[B, L, ...]``; prev_actions ``[B, L, A]`` (a_{t−1}); is_first ``[B, L]``.
            state: optional carried-over ``{"h", "z"}`` ``[B, ...]`` (zeros when omitted).
        Returns:
            ``h`` ``[B, L, deter]``, ``z`` ``[B, L, stoch, classes]`` (posterior sample),
            ``z_flat`` ``[B, L, stoch·classes]``, ``post_logits`` and ``prior_logits``
            ``[B, L, stoch, classes]``, ``features`` ``[B, L, deter + stoch·classes]``.
        """
        inputs = self.preprocess(obs, prev_actions, is_first)
        return self.observe_inputs(inputs, prev_actions, is_first, state, sample, generator)

    def observe_inputs(
        self,
        inputs: dict[str, torch.Tensor],
        prev_actions: torch.Tensor,
        is_first: torch.Tensor,
        state: dict[str, torch.Tensor] | None = None,
        sample: bool = True,
        generator: torch.Generator | None = None,
    ) -> dict[str, torch.Tensor]:
        """:meth:`observe` on inputs already returned by :meth:`preprocess`."""
        batch, length = is_first.shape
        if state is not None and tuple(state["h"].shape[:1]) != (batch,):
            raise ValueError(f"state batch {tuple(state['h'].shape)} does not match B = {batch}")
        with record_function("dreamer/encoder"):
            embed = self.encoder.encode(inputs).unflatten(0, (batch, length))
        with record_function("dreamer/rssm_scan"):
            out = self.rssm.observe(embed, prev_actions.float(), is_first, state, sample, generator)
        latent_shape = (self.rssm.stoch, self.rssm.classes)
        return {
            "h": out["h"],
            "z": out["z"].unflatten(-1, latent_shape),
            "z_flat": out["z"],
            "post_logits": out["post_logits"].unflatten(-1, latent_shape),
            "prior_logits": out["prior_logits"].unflatten(-1, latent_shape),
            "features": self.rssm.features(out["h"], out["z"]),
        }

    def img_step(
        self,
        state: dict[str, torch.Tensor],
        prev_action: torch.Tensor,
        sample: bool = True,
        generator: torch.Generator | None = None,
    ) -> dict[str, torch.Tensor]:
        """One prior step from ``{"h", "z"}`` ``[N, ...]`` with action ``[N, A]``."""
        return self.rssm.img_step(state, prev_action, sample, generator)

    def obs_step(
        self,
        state: dict[str, torch.Tensor],
        prev_action: torch.Tensor,
        obs: dict[str, torch.Tensor],
        is_first: torch.Tensor,
        sample: bool = True,
        generator: torch.Generator | None = None,
    ) -> tuple[dict[str, torch.Tensor], dict[str, torch.Tensor]]:
        """One posterior step for batched ``[N, ...]`` observations; returns (posterior, prior)."""
        embed = self.encoder(obs)
        return self.rssm.obs_step(state, prev_action, embed, is_first, sample, generator)

    def features(self, state: dict[str, torch.Tensor]) -> torch.Tensor:
        return self.rssm.features(state["h"], state["z"])

    def decode(self, features: torch.Tensor) -> dict[str, torch.Tensor]:
        """Decoder means per key for features ``[..., F]`` (images ``[..., H, W, C]`` in
        [−0.5, 0.5], as the environment's HWC layout)."""
        lead = features.shape[:-1]
        out = self.decoder(features.reshape(-1, features.shape[-1]))
        for key in self.encoder.image_keys:
            out[key] = out[key].permute(0, 2, 3, 1)
        return {key: value.reshape(*lead, *value.shape[1:]) for key, value in out.items()}

    def imagine(
        self,
        start_state: dict[str, torch.Tensor],
        policy: Policy,
        horizon: int,
        generator: torch.Generator | None = None,
    ) -> dict[str, torch.Tensor]:
        """Roll the prior ``horizon`` steps from ``start_state`` with actions from ``policy``.

        ``policy(sg(features) [N, F]) -> (action [N, A], policy_params [N, P])``; the action at s_t
        is sampled from the policy on the stop-gradient features and fed to img_step.

        Returns:
            ``h``, ``z`` ``[N, H+1, ...]`` (s_0 = start), ``features`` ``[N, H+1, F]``,
            ``actions`` ``[N, H+1, A]`` (actions[:, 0] = 0, actions[:, t+1] sampled at s_t),
            ``policy_params`` ``[N, H, P]`` (policy at s_0..s_{H−1}). Under autocast, ``h``,
            ``z`` and ``features`` are in the autocast dtype (the dtype every product reads them
            in); the GRU still carries h in float32 from step to step. ``features`` (and so
            ``h`` and ``z``) is a view of time-major storage ``[H+1, N, F]``.
        """
        if horizon < 1:
            raise ValueError(f"imagination horizon must be >= 1, got {horizon}")
        with record_function("dreamer/imagination"):
            return self._imagine(start_state, policy, horizon, generator)

    def _imagine(self, start_state, policy: Policy, horizon: int, generator) -> dict:
        # Each step's features are built once, in the dtype the products read them in (img_step
        # returns h and z so): the policy reads them (detached) and the stack of them is the
        # trajectory's features; h and z are views of it.
        state = {"h": start_state["h"], "z": start_state["z"]}
        features, actions, params = [autocast_input(self.features(state))], [], []
        with frozen_weights_cast(self.rssm):
            for _ in range(horizon):
                action, policy_params = policy(features[-1].detach())
                state = self.rssm.img_step(state, action, sample=True, generator=generator)
                features.append(self.rssm.features(state["h_input"], state["z"]))
                actions.append(action)
                params.append(policy_params)
        # Stored time-major (each step's rows contiguous, as are the first H steps' together);
        # the heads read it in that order (``heads._row_matrix``).
        features_N_H1 = torch.stack(features, dim=0).transpose(0, 1)
        actions = [torch.zeros_like(actions[0])] + actions
        return {
            "h": features_N_H1[..., : self.rssm.deter],
            "z": features_N_H1[..., self.rssm.deter :],
            "features": features_N_H1,
            "actions": torch.stack(actions, dim=1),
            "policy_params": torch.stack(params, dim=1),
        }
