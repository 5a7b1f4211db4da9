"""A trained RLModule acting in a plain Gymnasium loop: deterministic actions, stateful for
DreamerV2 (h, z and the previous action carried between steps, reset at each episode).

The inputs mirror RLlib's env-to-module pipeline for one env: a batch of one observation
(``[1, ...]``), for stateful modules also ``state_in`` and ``is_first``; outputs are either
``actions`` (DreamerV2, DreamerV3) or ``action_dist_inputs`` (PPO; the distribution's
deterministic mode). RLlib's DreamerV3 folds a time axis out of its observations even at
inference, so it gets them as ``[1, 1, ...]`` and returns ``[1, 1, ...]`` actions.
Box actions are unsquashed from [-1, 1] to the env's bounds and clipped, like RLlib's
``normalize_actions``.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import gymnasium as gym
import numpy as np
import torch
from ray.rllib.core.columns import Columns
from ray.rllib.core.rl_module.rl_module import RLModule
from ray.rllib.utils.spaces.space_utils import unsquash_action

from auv_ray.envs.episode_metrics import EpisodeOutcome, EpisodeTally

if TYPE_CHECKING:
    from ray.rllib.core.rl_module.torch.torch_rl_module import TorchRLModule


class ModulePolicy:
    """Deterministic policy of an RLModule loaded from its checkpoint folder."""

    def __init__(self, module: RLModule, action_space: gym.Space):
        self.module = module
        self.action_space = action_space
        self._stateful = module.is_stateful()
        self._time_axis = any(c.__name__ == "DreamerV3RLModule" for c in type(module).__mro__)
        self._state: dict[str, torch.Tensor] | None = None
        self._is_first = True

    @classmethod
    def from_checkpoint(cls, module_path: str | Path, action_space: gym.Space) -> ModulePolicy:
        module = RLModule.from_checkpoint(str(module_path))
        cast("TorchRLModule", module).eval()  # the checkpoints hold torch modules
        return cls(module, action_space)

    def reset(self, seed: int) -> None:
        """Start an episode: zero recurrent state; reseed the module's sampling if it has one."""
        if self._stateful:
            self._state = {k: v.unsqueeze(0) for k, v in self.module.get_initial_state().items()}
        self._is_first = True
        reseed = getattr(self.module, "reseed", None)
        if callable(reseed):
            reseed(seed)

    def act(self, obs: Any) -> np.ndarray:
        observation = batch_of_one(obs)
        if self._time_axis:
            observation = _with_time_axis(observation)
        batch: dict[str, Any] = {Columns.OBS: observation}
        if self._stateful:
            batch[Columns.STATE_IN] = self._state
            batch["is_first"] = torch.tensor([1.0 if self._is_first else 0.0])
        with torch.no_grad():
            out = self.module.forward_inference(batch)
        if self._stateful:
            self._state = out[Columns.STATE_OUT]
        self._is_first = False
        if Columns.ACTIONS in out:
            action = out[Columns.ACTIONS]
        else:
            dist_cls = self.module.get_inference_action_dist_cls()
            action = (
                dist_cls.from_logits(out[Columns.ACTION_DIST_INPUTS]).to_deterministic().sample()
            )
        action = action.detach().cpu().numpy()[0]
        if self._time_axis:
            action = action[0]
        if isinstance(self.action_space, gym.spaces.Box):
            action = np.asarray(unsquash_action(action, self.action_space), dtype=np.float32)
            action = np.clip(action, self.action_space.low, self.action_space.high)
        return action


def greedy_outcomes(
    module: RLModule, env: gym.Env, seeds: range | list[int]
) -> list[EpisodeOutcome]:
    """One deterministic episode per seed (env and module sampling reseeded by it), in-process:
    each episode's outcome (success, collision, return, cross-track error overall and near
    corners), tallied as training and ``python -m auv_ray.evaluate`` tally it."""
    policy = ModulePolicy(module, env.action_space)
    outcomes = []
    for seed in seeds:
        obs, _ = env.reset(seed=int(seed))
        policy.reset(int(seed))
        tally = EpisodeTally()
        done = False
        while not done:
            obs, reward, terminated, truncated, info = env.step(policy.act(obs))
            tally.add_step(info, float(reward))
            done = terminated or truncated
        outcomes.append(tally.outcome())
    return outcomes


def greedy_episodes(
    module: RLModule, env: gym.Env, seeds: range | list[int]
) -> tuple[list[float], list[bool]]:
    """:func:`greedy_outcomes`' returns and whether each reached the goal without a collision."""
    outcomes = greedy_outcomes(module, env, seeds)
    return [o.episode_return for o in outcomes], [o.success for o in outcomes]


def batch_of_one(obs: Any) -> Any:
    """An observation (array or dict of arrays) as a batch of one torch tensor per key."""
    if isinstance(obs, dict):
        return {k: batch_of_one(v) for k, v in obs.items()}
    return torch.from_numpy(np.ascontiguousarray(obs)).unsqueeze(0)


def _with_time_axis(batch: Any) -> Any:
    if isinstance(batch, dict):
        return {k: _with_time_axis(v) for k, v in batch.items()}
    return batch.unsqueeze(1)
