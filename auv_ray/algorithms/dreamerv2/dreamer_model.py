"""``DreamerV2Model``: world model, actor, critic and slow critic, with acting and all losses.

This is the plain ``nn.Module`` that the RLlib learner and RLModule wrap. It works on any Gymnasium
``Box`` (1-D vector or 3-D HWC image) or ``Dict`` of such Boxes observation space and a 1-D ``Box``
(agent-facing, normalised to [−1, 1]) or ``Discrete`` action space (one-hot inside the model).
A non-dict observation is handled as the single key ``"obs"``.

Time alignment of one replayed row t (the official DreamerV2 convention)::

    env:        o_0 --a_0--> (r_1, o_1) --a_1--> (r_2, o_2) --a_2--> ... (r_T, o_T, terminated)
    row t:      t=0           t=1                 t=2                    t=T
    obs         o_0           o_1                 o_2                    o_T
    prev_action 0             a_0                 a_1                    a_{T-1}
    reward      0             r_1                 r_2                    r_T
    is_first    1             0                   0                      0
    is_terminal 0             0                   0                      1 (0 if truncated)

    RSSM:       h_t = f(h_{t-1}, z_{t-1}, prev_action_t);  z_t ~ q(z | h_t, o_t)
    heads at s_t = (h_t, z_t):  reward → reward_t (tanh-squashed target by default),
                                continue → γ·(1 − is_terminal_t)

Where ``is_first_t`` is set, h, z and prev_action are multiplied by 0 before the step (the zero
initial state), so an episode junction inside a window resets the sequence model.

Imagination (``compute_losses``) starts from all B·L posterior states (detached), rolls H prior
steps with actions from the actor on stop-gradient features::

    s_0 (posterior) --a_1 ~ π(s_0)--> s_1 --a_2 ~ π(s_1)--> ... --a_H--> s_H
    reward r_t = reward_head(s_t), disc_t = σ(continue_head(s_t)) (γ folded in), t = 0..H,
    disc_0 := γ·(1 − is_terminated of the start row);  w = cumprod([1, disc_0..disc_{H−1}])
    R_t = r_t + disc_t·((1−λ)·v'(s_{t+1}) + λ·R_{t+1}),  R_H = v'(s_H)   (v' = slow critic)
    critic: mean_t<H  w_t·(v(s_t) − sg R_t)²/2
    actor:  −mean_t<H−1 sg(w_t)·(obj_t + η·H[π(s_t)]),  obj_t = R_{t+1} (dynamics) or
            log π(sg a_{t+1} | s_t)·sg(R_{t+1} − v'(s_t)) (reinforce) or their mix.

Gradient isolation: the world-model loss reaches only world-model parameters; the imagination
runs with the world model's parameters frozen (``requires_grad`` off), so the actor loss
backpropagates through the dynamics into the actor but gives the world model no gradient; the
critic sees detached features. The initial weights and every sample come from
``model_config["seed"]``: weights are drawn under a forked global RNG seeded with it, samples
from per-device ``torch.Generator``s (state in :meth:`DreamerV2Model.get_rng_state`).

Precision: with ``precision="bfloat16"`` the losses run under ``torch.autocast`` to bfloat16, so
matrix products and convolutions take bfloat16 inputs; every network returns float32 (heads,
actor, decoder, latent logits), the GRU's norm, gates and state h are float32, and so are the
distributions, λ-returns and losses. The posterior scan's step-by-step products (B rows each)
stay in float32, where bfloat16's casts would cost more than they save. In imagination the
sampled latents are made in bfloat16 (one-hot vectors are exact in it) and each step casts h
once for all its readers. Acting (:meth:`act`) always runs in float32.
"""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

import gymnasium as gym
import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from auv_ray.algorithms.dreamerv2 import losses as L
from auv_ray.algorithms.dreamerv2.distributions import OneHotStraightThrough
from auv_ray.algorithms.dreamerv2.loss_config import DreamerV2LossConfig
from auv_ray.algorithms.dreamerv2.model_sizes import MODEL_SIZE_FIELDS, resolve_model_size
from auv_ray.algorithms.dreamerv2.networks.heads import Actor, ScalarHead, scalar_heads
from auv_ray.algorithms.dreamerv2.settings import SETTINGS
from auv_ray.algorithms.dreamerv2.spaces import resolve_actor_grad
from auv_ray.algorithms.dreamerv2.world_model import WorldModel, frozen

SINGLE_OBS_KEY = "obs"

#: Keys accepted in ``model_config`` besides the :class:`ModelSize` fields.
MODEL_CONFIG_KEYS = ("model_size", "seed", "expl_noise", *MODEL_SIZE_FIELDS)


def _space_shapes(observation_space: gym.Space) -> tuple[dict[str, tuple[int, ...]], bool]:
    """Observation key → shape, and whether the space is a Dict."""
    if isinstance(observation_space, gym.spaces.Dict):
        shapes = {}
        for key, space in observation_space.spaces.items():
            if not isinstance(space, gym.spaces.Box):
                raise ValueError(
                    f"observation space {key!r} is {type(space).__name__}; only Box sub-spaces "
                    "are supported"
                )
            shapes[key] = tuple(space.shape)
        return shapes, True
    if isinstance(observation_space, gym.spaces.Box):
        return {SINGLE_OBS_KEY: tuple(observation_space.shape)}, False
    raise ValueError(
        f"observation space {type(observation_space).__name__} is not supported; use Box or "
        "Dict of Box"
    )


def check_loss_scales(loss_config: DreamerV2LossConfig, obs_keys) -> None:
    """``loss_scales`` may name only "reward", "continue" and this model's observation keys."""
    allowed = {"reward", "continue", *obs_keys}
    bad = set(loss_config.loss_scales) - allowed
    if bad:
        raise ValueError(f"unknown loss_scales {sorted(bad)}; allowed: {sorted(allowed)}")


class _LossInputs(NamedTuple):
    """A validated ``[B, L]`` training batch, as floats (actions as vectors)."""

    rewards_B_L: torch.Tensor
    obs: dict[str, torch.Tensor]
    prev_actions_B_L: torch.Tensor
    is_first_B_L: torch.Tensor
    is_terminated_B_L: torch.Tensor


def _precision(cfg: DreamerV2LossConfig, device: torch.device) -> torch.autocast:
    """The losses' precision context: bfloat16 matrix products under autocast, or float32."""
    return torch.autocast(device.type, torch.bfloat16, enabled=cfg.precision == "bfloat16")


class DreamerV2Model(nn.Module):
    """World model, actor, critic and slow critic of DreamerV2.

    Args:
        observation_space: Box (1-D or HWC image) or Dict of such Boxes.
        action_space: 1-D Box (actions normalised to [−1, 1]) or Discrete.
        model_config: ``{"model_size": "nano" | "small" | "thesis", <ModelSize field>: value,
            "seed": int or None, "expl_noise": float (default: its setting's)}``. With ``seed``
            None (the default) the seed is drawn from the global torch RNG, so a globally seeded
            process (RLlib ``debugging(seed=...)``) still gives the same result for the same seed.
    """

    return_range_ema: torch.Tensor  # a buffer

    def __init__(self, observation_space: gym.Space, action_space: gym.Space, model_config: dict):
        super().__init__()
        unknown = set(model_config) - set(MODEL_CONFIG_KEYS)
        if unknown:
            raise ValueError(
                f"unknown model_config keys {sorted(unknown)}; allowed: {list(MODEL_CONFIG_KEYS)}"
            )
        self.size = resolve_model_size(model_config)
        self.obs_shapes, self.obs_is_dict = _space_shapes(observation_space)
        if isinstance(action_space, gym.spaces.Discrete):
            self.is_discrete = True
            self.action_dim = int(action_space.n)
        elif isinstance(action_space, gym.spaces.Box) and len(action_space.shape) == 1:
            self.is_discrete = False
            self.action_dim = int(action_space.shape[0])
        else:
            raise ValueError(
                f"action space {action_space} is not supported; use a 1-D Box or Discrete"
            )
        self.action_space = action_space
        expl_noise = SETTINGS["expl_noise"]
        self.expl_noise = model_config.get("expl_noise", expl_noise.default)
        problem = expl_noise.rule.problem(self.expl_noise)
        if problem:
            raise ValueError(f"model_config['expl_noise'] {problem}, got {self.expl_noise!r}")
        seed = model_config.get("seed")
        if seed is None:
            # Derived from the global torch RNG, which RLlib seeds from `debugging(seed=...)`.
            seed = int(torch.randint(0, 2**62, (1,)).item())
        if not isinstance(seed, int | np.integer) or isinstance(seed, bool):
            raise ValueError(f"model_config['seed'] must be an integer or None, got {seed!r}")
        self.seed = int(seed)
        self._generators: dict[str, torch.Generator] = {}

        # Initial weights come from the seed too, without touching the global torch RNG.
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(self.seed)
            size = self.size
            self.world_model = WorldModel(self.obs_shapes, self.action_dim, size)
            feature_dim = self.world_model.feature_dim
            self.actor = Actor(
                feature_dim,
                self.action_dim,
                self.is_discrete,
                size.actor_units,
                size.actor_layers,
                size.min_std,
            )
            self.critic = ScalarHead(feature_dim, size.critic_units, size.critic_layers)
            self.slow_critic = ScalarHead(feature_dim, size.critic_units, size.critic_layers)
        self.update_slow_critic()
        for p in self.slow_critic.parameters():
            p.requires_grad_(False)
        # EMA of the λ-returns' 5–95 % percentile range (used with ``return_normalization``).
        self.register_buffer("return_range_ema", torch.zeros(()))

    # ---------------------------------------------------------------- bookkeeping

    def parameter_counts(self) -> dict[str, int]:
        """Trainable parameters per part (slow critic excluded) and their ``total``."""
        wm = self.world_model
        parts = {
            "encoder": wm.encoder,
            "rssm": wm.rssm,
            "decoder": wm.decoder,
            "reward": wm.reward_head,
            "continue": wm.continue_head,
            "actor": self.actor,
            "critic": self.critic,
        }
        counts = {name: sum(p.numel() for p in m.parameters()) for name, m in parts.items()}
        counts["world_model"] = sum(p.numel() for p in wm.parameters())
        counts["total"] = counts["world_model"] + counts["actor"] + counts["critic"]
        return counts

    def generator(self, device: torch.device | str) -> torch.Generator:
        """The seeded generator for ``device`` (one per device type)."""
        device = torch.device(device)
        key = str(device)
        if key not in self._generators:
            gen = torch.Generator(device=device)
            gen.manual_seed(self.seed)
            self._generators[key] = gen
        return self._generators[key]

    def get_rng_state(self) -> dict[str, torch.Tensor]:
        """Generator states per device (for exact checkpoint restore), the model's included."""
        self.generator(self._device())
        return {key: gen.get_state() for key, gen in self._generators.items()}

    def set_rng_state(self, state: dict[str, torch.Tensor]) -> None:
        for key, value in state.items():
            self.generator(key).set_state(value)

    def _device(self) -> torch.device:
        return next(self.critic.parameters()).device

    def update_slow_critic(self) -> None:
        """Hard copy critic → slow critic (official slow_target_fraction 1)."""
        self.slow_critic.load_state_dict(self.critic.state_dict())

    def initial_state(self, batch_size: int) -> dict[str, torch.Tensor]:
        """Zero state ``{"h": [B, deter], "z": [B, stoch·classes], "a": [B, action_dim]}``."""
        device = self._device()
        state = self.world_model.initial_state(batch_size, device)
        state["a"] = torch.zeros(batch_size, self.action_dim, device=device)
        return state

    def _obs_dict(self, obs) -> dict[str, torch.Tensor]:
        if self.obs_is_dict:
            if not isinstance(obs, dict):
                raise ValueError(
                    f"observations must be a dict with keys {sorted(self.obs_shapes)}, got "
                    f"{type(obs).__name__}"
                )
            return dict(obs)
        if isinstance(obs, dict):
            raise ValueError("observations must be a tensor for a non-Dict observation space")
        return {SINGLE_OBS_KEY: obs}

    def _action_vector(self, actions: torch.Tensor) -> torch.Tensor:
        """Float action vectors ``[..., A]``; Discrete int indices ``[...]`` become one-hot."""
        if self.is_discrete and not torch.is_floating_point(actions):
            return F.one_hot(actions.long(), self.action_dim).float()
        return actions.float()

    # ---------------------------------------------------------------- acting

    @torch.no_grad()
    def act(
        self,
        obs: dict[str, torch.Tensor] | torch.Tensor,
        state: dict[str, torch.Tensor],
        is_first: torch.Tensor,
        explore: bool,
    ) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        """One policy step for batched observations ``[B, ...]`` (no time axis).

        The state rows where ``is_first`` is set are reset before the step. The latent is sampled
        (official ``eval_state_mean: False``); the action is sampled when ``explore`` (plus
        ``expl_noise``), else the mode. Returns actions ``[B, A]`` in [−1, 1] (Box) or ``[B]``
        int64 (Discrete) and the new state whose ``"a"`` is the action just taken (one-hot for
        Discrete).
        """
        obs = self._obs_dict(obs)
        batch = state["h"].shape[0]
        for key, shape in self.obs_shapes.items():
            if tuple(obs[key].shape) != (batch, *shape):
                raise ValueError(
                    f"act expects observation {key!r} as [B, {', '.join(map(str, shape))}] = "
                    f"{(batch, *shape)}, got {tuple(obs[key].shape)}"
                )
        if tuple(is_first.shape) != (batch,):
            raise ValueError(f"is_first must be [B] = ({batch},), got {tuple(is_first.shape)}")
        generator = self.generator(state["h"].device)
        post, _ = self.world_model.obs_step(
            {"h": state["h"], "z": state["z"]}, state["a"], obs, is_first, True, generator
        )
        dist = self.actor.dist(self.actor(self.world_model.features(post)))
        action = dist.sample(generator) if explore else dist.mode()
        if explore and self.expl_noise > 0.0:
            action = self._action_noise(action, generator)
        new_state = {"h": post["h"], "z": post["z"], "a": action}
        if self.is_discrete:
            return action.argmax(-1), new_state
        return action, new_state

    def _action_noise(self, action: torch.Tensor, generator: torch.Generator) -> torch.Tensor:
        """Official ``common.action_noise``: Gaussian (clipped) or ε-mixing with uniform."""
        if self.is_discrete:
            probs = self.expl_noise / self.action_dim + (1.0 - self.expl_noise) * action
            return OneHotStraightThrough(probs.clamp_min(1e-8).log()).sample(generator)
        noise = torch.randn(action.shape, generator=generator, device=action.device)
        return (action + self.expl_noise * noise).clamp(-1.0, 1.0)

    # ---------------------------------------------------------------- training

    def compute_losses(
        self, batch: dict, loss_config: DreamerV2LossConfig | dict
    ) -> tuple[dict[str, torch.Tensor], dict[str, torch.Tensor]]:
        """World-model, actor and critic losses for a ``[B, L]`` batch (see the module docstring).

        ``loss_config`` is a :class:`DreamerV2LossConfig` (or a dict of its fields to override).
        Returns ``(losses, metrics)``: losses ``{"world_model", "actor", "critic"}`` scalars,
        metrics detached scalars.
        """
        cfg, inputs = self._loss_inputs(batch, loss_config)
        with _precision(cfg, inputs.rewards_B_L.device):
            return self._losses(inputs, cfg)

    def world_model_loss(
        self, batch: dict, loss_config: DreamerV2LossConfig | dict
    ) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
        """The world-model loss alone for a ``[B, L]`` batch, and its detached metrics: the
        ``world_model`` loss of :meth:`compute_losses` without imagining for the actor and
        critic (for training or probing the representation by itself)."""
        cfg, inputs = self._loss_inputs(batch, loss_config)
        with _precision(cfg, inputs.rewards_B_L.device):
            generator = self.generator(inputs.rewards_B_L.device)
            wm_loss, _, metrics = self._world_model_losses(inputs, cfg, generator)
        return wm_loss, {key: value.detach() for key, value in metrics.items()}

    def _loss_inputs(
        self, batch: dict, loss_config: DreamerV2LossConfig | dict
    ) -> tuple[DreamerV2LossConfig, _LossInputs]:
        """The checked config and the validated float inputs of a ``[B, L]`` batch."""
        cfg = DreamerV2LossConfig.from_mapping(loss_config)
        check_loss_scales(cfg, self.obs_shapes)
        obs = self._obs_dict(batch["obs"])
        rewards_B_L = batch["rewards"].float()
        if rewards_B_L.dim() != 2:
            raise ValueError(f"rewards must be [B, L], got {tuple(rewards_B_L.shape)}")
        is_first_B_L = batch["is_first"].float()
        is_terminated_B_L = batch["is_terminated"].float()
        for name, value in (("is_first", is_first_B_L), ("is_terminated", is_terminated_B_L)):
            if value.shape != rewards_B_L.shape:
                raise ValueError(
                    f"{name} must be [B, L] = {tuple(rewards_B_L.shape)} like rewards, got "
                    f"{tuple(value.shape)}"
                )
        prev_actions_B_L = self._action_vector(batch["prev_actions"])
        return cfg, _LossInputs(rewards_B_L, obs, prev_actions_B_L, is_first_B_L, is_terminated_B_L)

    def _losses(
        self, batch: _LossInputs, cfg: DreamerV2LossConfig
    ) -> tuple[dict[str, torch.Tensor], dict[str, torch.Tensor]]:
        """:meth:`compute_losses` on validated float inputs (inside the precision context)."""
        generator = self.generator(batch.rewards_B_L.device)
        wm_loss, post, metrics = self._world_model_losses(batch, cfg, generator)

        # Behaviour learning in imagination (official ActorCritic.train).
        start = {
            "h": post["h"].detach().flatten(0, 1),
            "z": post["z_flat"].detach().flatten(0, 1),
        }
        actor_loss, critic_loss, behaviour_metrics = self._behaviour_losses(
            start, batch.is_terminated_B_L.flatten(), cfg, generator
        )
        metrics.update(behaviour_metrics)
        losses = {"world_model": wm_loss, "actor": actor_loss, "critic": critic_loss}
        return losses, {key: value.detach() for key, value in metrics.items()}

    def _world_model_losses(
        self, batch: _LossInputs, cfg: DreamerV2LossConfig, generator: torch.Generator
    ) -> tuple[torch.Tensor, dict[str, torch.Tensor], dict[str, torch.Tensor]]:
        """The world-model loss (paper eq. 2 / official ``WorldModel.loss``), the posterior it
        observed and its metrics."""
        rewards_B_L, obs, prev_actions_B_L, is_first_B_L, is_terminated_B_L = batch
        scales = cfg.loss_scales
        wm = self.world_model
        inputs = wm.preprocess(obs, prev_actions_B_L, is_first_B_L)
        post = wm.observe_inputs(inputs, prev_actions_B_L, is_first_B_L, generator=generator)
        features_B_L = post["features"]
        kl_loss, kl_value = L.kl_balanced_loss(
            post["post_logits"],
            post["prior_logits"],
            cfg.kl_balance,
            cfg.kl_free_nats,
            cfg.kl_free_avg,
        )
        recon = L.reconstruction_losses(wm.decoder(features_B_L.flatten(0, 1)), inputs)
        reward_targets_B_L = L.transform_rewards(rewards_B_L, cfg.reward_transform)
        heads = [wm.reward_head] + ([wm.continue_head] if cfg.pred_continue else [])
        head_outs = scalar_heads(heads, features_B_L)
        reward_loss = L.reward_loss(head_outs[0], reward_targets_B_L)
        wm_loss = cfg.kl_scale * kl_loss + scales.get("reward", 1.0) * reward_loss
        for key, value in recon.items():
            wm_loss = wm_loss + scales.get(key, 1.0) * value
        metrics: dict[str, torch.Tensor] = {}
        if cfg.pred_continue:
            cont_loss = L.continue_loss(
                head_outs[1], L.continue_targets(is_terminated_B_L, cfg.gamma)
            )
            wm_loss = wm_loss + scales.get("continue", 1.0) * cont_loss
            metrics["wm/continue_loss"] = cont_loss
        with torch.no_grad():
            prior_entropy = OneHotStraightThrough(post["prior_logits"]).entropy().sum(-1).mean()
            post_entropy = OneHotStraightThrough(post["post_logits"]).entropy().sum(-1).mean()
        metrics.update(
            {
                "wm/loss": wm_loss,
                "wm/kl": kl_value,
                "wm/kl_loss": kl_loss,
                "wm/prior_entropy": prior_entropy,
                "wm/posterior_entropy": post_entropy,
                "wm/reward_loss": reward_loss,
                **{f"wm/loss_{key}": value for key, value in recon.items()},
            }
        )
        return wm_loss, post, metrics

    def _behaviour_losses(
        self,
        start: dict[str, torch.Tensor],
        start_is_terminated_N: torch.Tensor,
        cfg: DreamerV2LossConfig,
        generator: torch.Generator,
    ) -> tuple[torch.Tensor, torch.Tensor, dict[str, torch.Tensor]]:
        """Actor and critic losses from an H-step imagination out of the (detached) start states
        ``[N, ...]``; ``start_is_terminated_N`` sets disc_0 (official ``ActorCritic.train``)."""
        gamma = cfg.gamma
        actor_grad = resolve_actor_grad(cfg.actor_grad, self.action_space)

        # Only the dynamics objective backpropagates through imagined actions; for pure
        # REINFORCE the rollout is built without a graph (the world model is frozen anyway).
        detach_actions = actor_grad == "reinforce"

        def policy(features: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
            params = self.actor(features)
            action = self.actor.dist(params).sample(generator)
            return (action.detach() if detach_actions else action), params

        wm = self.world_model
        with frozen(wm):
            traj = wm.imagine(start, policy, cfg.horizon, generator)
            features_N_H1 = traj["features"]
            # Heads on the same features share one first-layer product (slow critic frozen too).
            heads = [wm.reward_head, self.slow_critic]
            heads += [wm.continue_head] if cfg.pred_continue else []
            head_outs = scalar_heads(heads, features_N_H1)
            rewards_N_H1, slow_values_N_H1 = head_outs[:2]
            # disc_0 is the real γ·(1 − terminated) of the start row, so the head starts at s_1.
            if cfg.pred_continue:
                disc_N_H = torch.sigmoid(head_outs[2][:, 1:])
            else:
                disc_N_H = torch.full_like(rewards_N_H1[:, 1:], gamma)
        true_first_N = L.continue_targets(start_is_terminated_N, gamma)
        disc_N_H1 = torch.cat([true_first_N.unsqueeze(-1), disc_N_H], dim=-1)
        weights_N_H1 = L.imagination_weights(disc_N_H1).detach()
        returns_N_H = L.lambda_returns(
            rewards_N_H1[:, :-1],
            slow_values_N_H1[:, :-1],
            disc_N_H1[:, :-1],
            slow_values_N_H1[:, -1],
            cfg.lambda_,
        )

        values_N_H = self.critic(features_N_H1[:, :-1].detach())
        critic_loss = L.critic_loss(values_N_H, returns_N_H, weights_N_H1[:, :-1])

        dist = self.actor.dist(traj["policy_params"][:, :-1])
        actions_N_Hm1 = traj["actions"][:, 1:-1].detach()
        log_probs = dist.log_prob(actions_N_Hm1)
        entropy = dist.entropy()
        actor_returns_N_Hm1 = returns_N_H[:, 1:]
        baseline_N_Hm1 = slow_values_N_H1[:, :-2].detach()
        metrics: dict[str, torch.Tensor] = {}
        if cfg.return_normalization:
            scale = self._update_return_scale(returns_N_H, cfg)
            actor_returns_N_Hm1, baseline_N_Hm1 = L.normalised_returns(
                actor_returns_N_Hm1, baseline_N_Hm1, scale
            )
            metrics["imagined/return_range_ema"] = self.return_range_ema.clone()
            metrics["imagined/return_scale"] = scale
        objective = L.actor_objective(
            actor_returns_N_Hm1,
            baseline_N_Hm1,
            log_probs,
            actor_grad,
            cfg.actor_grad_mix,
        )
        actor_loss = L.actor_loss(objective, entropy, weights_N_H1[:, :-2], cfg.actor_entropy)
        metrics.update(self._entropy_per_dim_metrics(dist))
        metrics |= {
            "actor/loss": actor_loss,
            "actor/entropy": entropy.mean(),
            "critic/loss": critic_loss,
            "imagined/return_mean": returns_N_H.mean(),
            "imagined/value_mean": values_N_H.mean(),
            "imagined/reward_mean": rewards_N_H1.mean(),
            "imagined/weight_mean": weights_N_H1.mean(),
            "imagined/discount_mean": disc_N_H1[:, 1:].mean(),
        }
        return actor_loss, critic_loss, metrics

    @torch.no_grad()
    def _update_return_scale(self, returns: torch.Tensor, cfg: DreamerV2LossConfig) -> torch.Tensor:
        """Moves the percentile-range EMA towards this batch's range; returns max(limit, EMA)."""
        decay = cfg.return_norm_decay
        batch_range = L.return_percentile_range(returns)
        self.return_range_ema.mul_(decay).add_((1.0 - decay) * batch_range)
        return self.return_range_ema.clamp_min(cfg.return_norm_limit)

    def _entropy_per_dim_metrics(self, dist) -> dict[str, torch.Tensor]:
        """``actor/entropy_dim<i>`` for Box actions (−1.58 per dimension means saturated)."""
        if self.is_discrete:
            return {}
        per_dim = dist.entropy_per_dim().detach().flatten(0, -2).mean(0)
        return {f"actor/entropy_dim{i}": value for i, value in enumerate(per_dim)}

    # ---------------------------------------------------------------- interpretability

    @torch.no_grad()
    def imagine_future(
        self,
        context_obs: dict[str, torch.Tensor] | torch.Tensor,
        context_prev_actions: torch.Tensor,
        context_is_first: torch.Tensor,
        future_actions: torch.Tensor,
    ) -> dict[str, torch.Tensor]:
        """Observe C real steps with the posterior, then roll the prior open loop on given actions.

        Args:
            context_obs: ``[B, C, ...]``; context_prev_actions ``[B, C, A]`` (or ``[B, C]`` ints
                for Discrete); context_is_first ``[B, C]``.
            future_actions: ``[B, H, A]`` (or ``[B, H]`` ints): ``future_actions[:, k]`` is the
                action that leads into step C+k, i.e. ``prev_actions[:, C+k]`` of the same window.
        Returns:
            per observation key ``[B, C+H, ...]`` (images uint8 HWC like the env, vectors float),
            ``"reward"`` ``[B, C+H]`` (reward-head mean, in the transformed reward space) and
            ``"continue"`` ``[B, C+H]`` (γ-scaled continue probability).
        """
        obs = self._obs_dict(context_obs)
        prev_actions = self._action_vector(context_prev_actions)
        future = self._action_vector(future_actions)
        if future.dim() != 3 or future.shape[0] != prev_actions.shape[0]:
            raise ValueError(
                f"future_actions must be [B, H, A] with B = {prev_actions.shape[0]}, got "
                f"{tuple(future_actions.shape)}"
            )
        generator = self.generator(prev_actions.device)
        wm = self.world_model
        post = wm.observe(obs, prev_actions, context_is_first.float(), generator=generator)
        state = {"h": post["h"][:, -1], "z": post["z_flat"][:, -1]}
        features = [post["features"]]
        for k in range(future.shape[1]):
            state = wm.img_step(state, future[:, k], sample=True, generator=generator)
            features.append(wm.features(state).unsqueeze(1))
        features_B_T = torch.cat(features, dim=1)
        decoded = wm.decode(features_B_T)
        out: dict[str, torch.Tensor] = {}
        for key, value in decoded.items():
            if key in wm.encoder.image_keys:
                out[key] = ((value + 0.5) * 255.0).round().clamp(0, 255).to(torch.uint8)
            else:
                out[key] = value
        out["reward"] = wm.reward_head(features_B_T)
        out["continue"] = torch.sigmoid(wm.continue_head(features_B_T))
        return out


def model_summary(model: DreamerV2Model) -> str:
    """One line per part with its parameter count (for logs and the benchmark)."""
    counts = model.parameter_counts()
    fields = ", ".join(f"{k}={v:,}" for k, v in counts.items())
    return f"DreamerV2Model({dataclasses.asdict(model.size)}) parameters: {fields}"


__all__ = ["MODEL_CONFIG_KEYS", "DreamerV2Model", "check_loss_scales", "model_summary"]
