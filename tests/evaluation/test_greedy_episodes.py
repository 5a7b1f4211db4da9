"""``greedy_episodes``: deterministic in-process episodes of an RLModule, one per seed."""

from __future__ import annotations

import gymnasium as gym

import auv_ray.envs  # noqa: F401  (registers the auv_ray/* ids)
from auv_ray.evaluation.policy import greedy_episodes


def _module(env: gym.Env):
    from ray.rllib.algorithms.ppo.torch.default_ppo_torch_rl_module import (
        DefaultPPOTorchRLModule,
    )
    from ray.rllib.core.rl_module.rl_module import RLModuleSpec

    return RLModuleSpec(
        module_class=DefaultPPOTorchRLModule,
        observation_space=env.observation_space,
        action_space=env.action_space,
        model_config={"fcnet_hiddens": [8], "vf_share_layers": True},
    ).build()


def test_one_reproducible_episode_per_seed():
    env = gym.make(
        "auv_ray/PathFollowing-v0",
        config={"observation": {"image": False, "vector": True}, "max_episode_steps": 20},
    )
    module = _module(env)
    returns, successes = greedy_episodes(module, env, range(3, 6))
    assert len(returns) == len(successes) == 3
    assert successes == [False, False, False]  # 20 steps cannot reach the goal
    assert len(set(returns)) == 3  # each seed its own path
    again, _ = greedy_episodes(module, env, [3, 4, 5])
    assert again == returns
