"""RLlib registration of every env id; registering does not start Ray."""

import pickle

import gymnasium as gym
import numpy as np
import pytest

from auv_ray.envs import ENV_IDS
from auv_ray.envs.auv_env import AUVEnv
from auv_ray.experiments.environments import (
    create_env,
    register_rllib_envs,
    registered_env_ids,
)


def test_registered_ids_cover_every_gymnasium_id():
    ids = registered_env_ids()
    assert ids == sorted(ENV_IDS)
    assert len(ids) == 9
    for env_id in ids:
        assert env_id in gym.registry


def test_register_rllib_envs_fills_tune_registry_without_starting_ray():
    import ray
    from ray.tune.registry import ENV_CREATOR, _global_registry

    was_initialized = ray.is_initialized()
    ids = register_rllib_envs()
    assert ray.is_initialized() == was_initialized
    assert ids == registered_env_ids()
    for env_id in ids:
        assert _global_registry.contains(ENV_CREATOR, env_id)
    creator = _global_registry.get(ENV_CREATOR, "auv_ray/HeadOn-v0")
    env = creator({"observation": {"image": False}})
    assert isinstance(env, AUVEnv) and env.scenario_name == "head_on"


def test_creator_takes_a_config_dict_and_seeds_nothing():
    # RLlib's EnvContext is a dict subclass; the slow test below passes a real one through RLlib.
    context = {"observation": {"lidar": True}, "render_mode": "rgb_array"}
    env = create_env("auv_ray/MovingObstacles-v0", context)
    assert env.render_mode == "rgb_array"
    assert set(env.observation_space.spaces) == {"dense", "image", "lidar"}
    assert env._np_random is None  # RLlib seeds it through reset(seed=...)
    first, _ = env.reset(seed=4)
    second, _ = create_env("auv_ray/MovingObstacles-v0", {"observation": {"lidar": True}}).reset(
        seed=4
    )
    np.testing.assert_array_equal(first["lidar"], second["lidar"])


def test_creator_is_picklable_and_rejects_bad_input():
    import functools

    creator = functools.partial(create_env, "auv_ray/Crossing-v0")
    env = pickle.loads(pickle.dumps(creator))({})
    env.reset(seed=0)
    env.step(np.zeros(2, dtype=np.float32))
    with pytest.raises(KeyError, match="auv_ray/MovingObstacles-v0"):
        create_env("auv_ray/Nope-v0", {})
    with pytest.raises(KeyError, match="observation.colour"):
        create_env("auv_ray/Crossing-v0", {"observation": {"colour": 1}})


def _sample_with_rllib(seed):
    from ray.rllib.algorithms.ppo import PPOConfig
    from ray.rllib.env.single_agent_env_runner import SingleAgentEnvRunner

    config = (
        PPOConfig()
        .environment("auv_ray/PathFollowing-v0", env_config={"observation": {"vector": True}})
        .env_runners(num_env_runners=0, num_envs_per_env_runner=2)
        .debugging(seed=seed)
    )
    runner = SingleAgentEnvRunner(config=config)
    try:
        episodes = runner.sample(num_timesteps=40, random_actions=True)
        env = runner.env.unwrapped.envs[0].unwrapped
        return episodes, env
    finally:
        runner.stop()


@pytest.mark.slow
def test_rllib_env_runner_builds_seeds_and_steps_the_registered_env():
    import ray

    register_rllib_envs()
    episodes, env = _sample_with_rllib(seed=5)
    again, _ = _sample_with_rllib(seed=5)
    assert not ray.is_initialized()
    assert isinstance(env, AUVEnv) and env.scenario_name == "path_following"
    assert sum(len(e) for e in episodes) == 40
    first_obs = np.stack([e.get_observations(0) for e in episodes])
    assert first_obs.shape[1:] == (34,) and first_obs.dtype == np.float32
    np.testing.assert_array_equal(first_obs, np.stack([e.get_observations(0) for e in again]))
