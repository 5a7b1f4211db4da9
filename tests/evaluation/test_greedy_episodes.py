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


def test_outcomes_are_the_evaluators_tally_of_the_same_episodes():
    from auv_ray.envs.episode_metrics import EpisodeTally
    from auv_ray.evaluation.policy import ModulePolicy, greedy_outcomes

    env = gym.make(
        "auv_ray/PathFollowing-v0",
        config={"observation": {"image": False, "vector": True}, "max_episode_steps": 30},
    )
    module = _module(env)
    outcomes = greedy_outcomes(module, env, [7, 8])
    returns, successes = greedy_episodes(module, env, [7, 8])
    assert [o.episode_return for o in outcomes] == returns
    assert [o.success for o in outcomes] == successes
    # the same episode stepped by hand: cross-track error and length as the env reports them
    policy = ModulePolicy(module, env.action_space)
    obs, _ = env.reset(seed=8)
    policy.reset(8)
    tally, done, ctes = EpisodeTally(), False, []
    while not done:
        obs, reward, terminated, truncated, info = env.step(policy.act(obs))
        tally.add_step(info, float(reward))
        ctes.append(abs(info["cross_track_error"]))
        done = terminated or truncated
    assert outcomes[1] == tally.outcome()
    assert outcomes[1].length == 30
    assert outcomes[1].mean_cross_track_error_m == sum(ctes) / 30 > 0.0
