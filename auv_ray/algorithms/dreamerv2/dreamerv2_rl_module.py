"""RLlib ``TorchRLModule`` around ``DreamerV2Model``: stateful acting and the training losses.

Acting (EnvRunners, evaluation): the recurrent state ``{"h", "z", "a"}`` (deterministic state,
stochastic latent, previous action) travels through RLlib's ``STATE_IN`` / ``STATE_OUT``
columns; rows with ``is_first == 1`` (see ``connectors.AddIsFirstToBatch``) are reset to the
zero state by ``DreamerV2Model.act`` before the step. ``_forward_inference`` takes the actor's
mode, ``_forward_exploration`` samples. Box actions are in [-1, 1] (RLlib's
``normalize_actions`` rescales them to the env bounds); Discrete actions are int64 indices.

Training (Learner): ``_forward_train`` receives the ``[B, L]`` replay batch (Dict observations
flattened to ``obs/<key>`` columns) and returns the model's losses and metrics.

Standalone use from a checkpoint::

    module = RLModule.from_checkpoint(f"{ckpt}/learner_group/learner/rl_module/default_policy")
    state = {k: v.unsqueeze(0) for k, v in module.get_initial_state().items()}
    out = module.forward_inference({"obs": obs_1xD, "state_in": state, "is_first": torch.ones(1)})
    action, state = out["actions"][0], out["state_out"]
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import torch
from ray.rllib.core.columns import Columns
from ray.rllib.core.rl_module.torch.torch_rl_module import TorchRLModule

from auv_ray.algorithms.dreamerv2.dreamer_model import DreamerV2Model
from auv_ray.algorithms.dreamerv2.loss_config import DreamerV2LossConfig
from auv_ray.algorithms.dreamerv2.model_sizes import MODEL_SIZE_FIELDS
from auv_ray.algorithms.dreamerv2.spaces import check_spaces

_OBS_PREFIX = Columns.OBS + "/"
_RNG_STATE_KEY = "_rng_state"
_TRAIN_KEYS = ("prev_actions", "rewards", "is_first", "is_terminated")
# What DreamerV2Config._model_config_auto_includes puts in the model_config.
_CONFIG_KEYS = ("model_size", "model_overrides", "seed", "expl_noise", "dreamer_loss")


class DreamerV2TorchRLModule(TorchRLModule):
    """Thin RLlib wrapper; the whole model lives in ``self.model`` (a ``DreamerV2Model``)."""

    framework = "torch"

    def setup(self) -> None:
        errors = check_spaces(self.observation_space, self.action_space)
        if errors:
            raise ValueError("DreamerV2TorchRLModule: " + "; ".join(errors))
        config = dict(self.model_config or {})
        missing = [key for key in _CONFIG_KEYS if key not in config]
        if missing:
            raise ValueError(
                f"DreamerV2TorchRLModule: model_config lacks {missing}; build the module through "
                "DreamerV2Config, whose settings fill them"
            )
        # Preset fields may come as top-level model_config keys (``config.rl_module(model_config=
        # {"deter": 64})``) or in DreamerV2Config.model_overrides; the latter win.
        overrides = {k: v for k, v in config.items() if k in MODEL_SIZE_FIELDS}
        overrides.update(config["model_overrides"])
        model_config = {
            "model_size": config["model_size"],
            **overrides,
            "seed": config["seed"],
            "expl_noise": float(config["expl_noise"]),
        }
        self.model = DreamerV2Model(self.observation_space, self.action_space, model_config)
        # Typed once here; "auto" actor_grad stays "auto" (the model resolves it by its space).
        self.loss_config = DreamerV2LossConfig.from_mapping(config["dreamer_loss"])
        self._obs_is_dict = isinstance(self.observation_space, gym.spaces.Dict)

    def reseed(self, seed: int) -> None:
        """Restarts the model's sampling generators from ``seed`` (one stream per EnvRunner)."""
        device = next(self.model.parameters()).device
        self.model.generator(device).manual_seed(int(seed))

    def get_state(self, components=None, *, not_components=None, inference_only=False, **kwargs):
        """Weights, plus the sampling generators' state when the full module is saved."""
        state = super().get_state(
            components, not_components=not_components, inference_only=inference_only, **kwargs
        )
        if not inference_only:
            state[_RNG_STATE_KEY] = {k: v.numpy() for k, v in self.model.get_rng_state().items()}
        return state

    def set_state(self, state: dict) -> None:
        state = dict(state)
        rng_state = state.pop(_RNG_STATE_KEY, None)
        super().set_state(state)
        if rng_state is not None:
            self.model.set_rng_state({k: torch.as_tensor(v) for k, v in rng_state.items()})

    def get_initial_state(self) -> dict[str, torch.Tensor]:
        """Zero state without batch dim: ``h [deter]``, ``z [stoch·classes]``, ``a [A]``."""
        return {k: v[0] for k, v in self.model.initial_state(1).items()}

    def _forward_inference(self, batch: dict[str, Any], **kwargs) -> dict[str, Any]:
        return self._act(batch, explore=False)

    def _forward_exploration(self, batch: dict[str, Any], **kwargs) -> dict[str, Any]:
        return self._act(batch, explore=True)

    def _forward_train(self, batch: dict[str, Any], **kwargs) -> dict[str, Any]:
        losses, metrics = self.model.compute_losses(self._train_batch(batch), self.loss_config)
        return {"losses": losses, "metrics": metrics}

    # ------------------------------------------------------------ helpers
    def _act(self, batch: dict[str, Any], explore: bool) -> dict[str, Any]:
        obs, had_time_rank = self._squeeze_time(batch[Columns.OBS])
        is_first_B = torch.as_tensor(batch["is_first"]).reshape(-1).float()
        state = {k: v for k, v in batch[Columns.STATE_IN].items()}
        # Inference mode (no autograd bookkeeping at all): acting never needs gradients.
        with torch.inference_mode():
            actions, new_state = self.model.act(obs, state, is_first_B, explore=explore)
        if had_time_rank:
            actions = actions.unsqueeze(1)
        return {Columns.ACTIONS: actions, Columns.STATE_OUT: new_state}

    def _squeeze_time(self, obs):
        """Removes the ``T = 1`` rank that RLlib adds for stateful modules, if present."""
        if self._obs_is_dict:
            spaces = self.observation_space.spaces
            had_time = any(obs[k].dim() == len(spaces[k].shape) + 2 for k in spaces)
            return ({k: obs[k].squeeze(1) if had_time else obs[k] for k in spaces}, had_time)
        had_time = obs.dim() == len(self.observation_space.shape) + 2
        return (obs.squeeze(1) if had_time else obs), had_time

    def _train_batch(self, batch: dict[str, Any]) -> dict[str, Any]:
        if self._obs_is_dict:
            obs = {k: batch[_OBS_PREFIX + k] for k in self.observation_space.spaces}
        else:
            obs = batch[Columns.OBS]
        out = {"obs": obs}
        for key in _TRAIN_KEYS:
            out[key] = batch[key].float()
        return out
