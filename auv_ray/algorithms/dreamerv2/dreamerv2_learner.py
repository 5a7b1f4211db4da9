"""DreamerV2 Learner: three isolated Adam optimisers, finite-checks, slow-critic copies.

Per update (official ``common/tfutils.py::Optimizer``):

* ``world_model``, ``actor`` and ``critic`` each have their own Adam (ε = 1e-5), and each
  optimiser's gradients come from its own loss only: ``backward(inputs=params)`` per loss,
  so the actor loss never moves the critic or the world model, and so on.
* Every loss component and every gradient is checked for finiteness. A non-finite update is
  skipped entirely (no optimiser steps, no weight decay), counted, and more than
  ``max_consecutive_nonfinite`` skipped updates in a row raise an error.
* Gradients are clipped to a global norm of ``grad_clip_norm`` (100) per optimiser; then the
  decoupled weight decay ``var ← (1 − wd)·var`` (not scaled by the lr) runs before each step.
* With ``num_learners > 1`` RLlib wraps the module in torch DDP; each learner gets its own
  ``B / num_learners`` sequences of the batch. The three ``backward(inputs=...)`` passes mark
  disjoint parameter sets ready, DDP's reducer averages every bucket across learners once all
  three passes have run, so every optimiser steps on the learners' mean gradient and the weights
  stay equal (``tests/algorithms/dreamerv2/test_multi_learner.py``).
* ``precision="bfloat16"`` runs the losses under bfloat16 autocast (``DreamerV2Model``); the
  weights, gradients and Adam states stay float32. On a CPU without native bfloat16 (AVX-512
  BF16 / AMX) the products are emulated and slower, which the learner warns about at build.
* With ``keep_freed_memory`` (the default) the learner's process keeps freed heap memory for
  the next update instead of faulting in fresh pages each time (``heap_memory.py``).
* The slow critic is a hard copy of the critic at the first update and every
  ``slow_critic_update`` (100) applied updates; the counters live in the Learner state and
  therefore in checkpoints.
"""

from __future__ import annotations

import logging
from typing import Any, cast

import torch
from ray.rllib.core.learner.learner import ParamDict
from ray.rllib.core.learner.torch.torch_learner import TorchLearner
from ray.rllib.utils.torch_utils import clip_gradients

from auv_ray.algorithms.dreamerv2.heap_memory import keep_freed_memory

logger = logging.getLogger(__name__)

OPTIMIZER_NAMES = ("world_model", "actor", "critic")
_STATE_KEY = "dreamerv2_counters"


def _cpu_bfloat16_supported() -> bool | None:
    """Whether oneDNN runs bfloat16 natively on this CPU (None when torch cannot tell)."""
    try:
        return bool(torch.ops.mkldnn._is_mkldnn_bf16_supported())
    except (AttributeError, RuntimeError):
        return None


class DreamerV2TorchLearner(TorchLearner):
    """Learner for ``DreamerV2TorchRLModule`` (single-agent, module id ``default_policy``)."""

    def build(self) -> None:
        if getattr(self.config, "torch_num_threads", None):
            torch.set_num_threads(self.config.torch_num_threads)
        if getattr(self.config, "keep_freed_memory", False):
            keep_freed_memory()
        super().build()
        if self.config.precision == "bfloat16" and self._device.type == "cpu":
            if _cpu_bfloat16_supported() is False:
                logger.warning(
                    "DreamerV2: precision='bfloat16' on a CPU without native bfloat16 "
                    "(AVX-512 BF16 or AMX); the products are emulated and the update will be "
                    "slower than with precision='float32'"
                )
        self._temp_losses: dict[str, dict[str, torch.Tensor]] = {}
        self._skip_step: dict[str, bool] = {}
        self._counters = {
            "num_updates_applied": 0,
            "num_nonfinite_skipped": 0,
            "consecutive_nonfinite": 0,
            "num_slow_critic_copies": 0,
        }

    def _model(self, module_id: str):
        return self.module[module_id].unwrapped().model

    def configure_optimizers_for_module(self, module_id: str, config=None) -> None:
        model = self._model(module_id)
        lrs = {
            "world_model": config.world_model_lr,
            "actor": config.actor_lr,
            "critic": config.critic_lr,
        }
        for name in OPTIMIZER_NAMES:
            params = list(getattr(model, name).parameters())
            self.register_optimizer(
                module_id=module_id,
                optimizer_name=name,
                # Fused: one kernel per parameter instead of about ten operations (on CPU, the
                # three optimisers' steps of a `small` update take 2.1 instead of 5.8 ms).
                optimizer=torch.optim.Adam(params, eps=config.adam_eps, fused=True),
                params=params,
                lr_or_lr_schedule=lrs[name],
            )

    def before_gradient_based_update(self, *, timesteps: dict[str, Any]) -> None:
        super().before_gradient_based_update(timesteps=timesteps)
        every = self.config.slow_critic_update
        if self._counters["num_updates_applied"] % every == 0:
            expected_copies = self._counters["num_updates_applied"] // every + 1
            if self._counters["num_slow_critic_copies"] < expected_copies:
                for module_id in self.module.keys():
                    self._model(module_id).update_slow_critic()
                self._counters["num_slow_critic_copies"] = expected_copies

    def compute_loss_for_module(
        self, *, module_id: str, config=None, batch: dict, fwd_out: dict
    ) -> torch.Tensor:
        losses: dict[str, torch.Tensor] = fwd_out["losses"]
        metrics: dict[str, torch.Tensor] = fwd_out["metrics"]
        components = {f"loss/{k}": v for k, v in losses.items()}
        components.update({k: v for k, v in metrics.items() if "loss" in k})
        bad = sorted(k for k, v in components.items() if not bool(torch.isfinite(v).all()))
        self._skip_step[module_id] = bool(bad)
        if bad:
            logger.warning("DreamerV2: non-finite loss components %s; skipping this update", bad)
        self._temp_losses[module_id] = losses
        self.metrics.log_dict(
            {k: float(v.detach()) for k, v in metrics.items()}, key=module_id, window=1
        )
        return cast(torch.Tensor, sum(losses[name] for name in OPTIMIZER_NAMES))

    def compute_gradients(self, loss_per_module: dict, **kwargs) -> ParamDict:
        grads: ParamDict = {}
        for module_id in list(self._temp_losses):
            losses = self._temp_losses.pop(module_id)
            if self._skip_step[module_id]:
                continue
            for index, name in enumerate(OPTIMIZER_NAMES):
                optim = self.get_optimizer(module_id, name)
                params = self.filter_param_dict_for_optimizer(self._params, optim)
                optim.zero_grad(set_to_none=True)
                losses[name].backward(
                    inputs=list(params.values()), retain_graph=index < len(OPTIMIZER_NAMES) - 1
                )
                for ref, param in params.items():
                    grads[ref] = param.grad if param.grad is not None else torch.zeros_like(param)
        return grads

    def postprocess_gradients_for_module(
        self, *, module_id: str, config=None, module_gradients_dict: ParamDict
    ) -> ParamDict:
        if self._skip_step.get(module_id) or not module_gradients_dict:
            return module_gradients_dict
        norms = {}
        for name, optim in self.get_optimizers_for_module(module_id):
            group = self.filter_param_dict_for_optimizer(module_gradients_dict, optim)
            norm = clip_gradients(
                group, grad_clip=config.grad_clip_norm, grad_clip_by="global_norm"
            )
            module_gradients_dict.update(group)
            norms[f"{name}_grad_norm"] = float(norm)
        finite = all(torch.isfinite(torch.as_tensor(v)) for v in norms.values())
        if not finite:
            logger.warning("DreamerV2: non-finite gradient norms %s; skipping this update", norms)
            self._skip_step[module_id] = True
        self.metrics.log_dict(norms, key=module_id, window=1)
        return module_gradients_dict

    def apply_gradients(self, gradients_dict: ParamDict) -> None:
        skipped = any(self._skip_step.values())
        if skipped:
            self._record_skip()
            return
        wd = self.config.weight_decay
        for pid, grad in gradients_dict.items():
            self._params[pid].grad = grad
        for module_id in self.module.keys():
            for _, optim in self.get_optimizers_for_module(module_id):
                if wd:
                    with torch.no_grad():
                        for group in optim.param_groups:
                            for param in group["params"]:
                                param.mul_(1.0 - wd)
                optim.step()
        self._counters["num_updates_applied"] += 1
        self._counters["consecutive_nonfinite"] = 0
        self._log_counters()

    def _record_skip(self) -> None:
        self._counters["num_nonfinite_skipped"] += 1
        self._counters["consecutive_nonfinite"] += 1
        self._log_counters()
        limit = self.config.max_consecutive_nonfinite
        if self._counters["consecutive_nonfinite"] > limit:
            raise RuntimeError(
                f"DreamerV2: {self._counters['consecutive_nonfinite']} consecutive updates had "
                f"non-finite losses or gradients (max_consecutive_nonfinite={limit}); training "
                "diverged — lower the learning rates or check the observations and rewards"
            )

    def _log_counters(self) -> None:
        for module_id in self.module.keys():
            self.metrics.log_dict(
                {
                    "num_updates_applied": self._counters["num_updates_applied"],
                    "num_nonfinite_skipped": self._counters["num_nonfinite_skipped"],
                    "num_slow_critic_copies": self._counters["num_slow_critic_copies"],
                },
                key=module_id,
                reduce="max",  # lifetime counters: the latest value is the largest
                window=1,
            )

    def get_state(self, components=None, *, not_components=None, **kwargs) -> dict:
        state = super().get_state(components, not_components=not_components, **kwargs)
        state[_STATE_KEY] = dict(self._counters)
        return state

    def set_state(self, state: dict) -> None:
        super().set_state(state)
        if _STATE_KEY in state:
            self._counters.update({k: int(v) for k, v in state[_STATE_KEY].items()})
