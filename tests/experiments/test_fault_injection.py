"""Fault injection: crashes at the chosen step of the chosen episodes, once per episode index."""

from __future__ import annotations

import gymnasium as gym
import pytest

from auv_ray.experiments.environments import make_experiment_env, split_env_config
from auv_ray.experiments.fault_injection import (
    FaultInjectionWrapper,
    InjectedFault,
    crashed_episodes,
    validate_fault_config,
)


def _episode(env, steps):
    env.reset(seed=0)
    for _ in range(steps):
        env.step(env.action_space.sample())


def test_crashes_once_per_chosen_episode_across_env_copies(tmp_path):
    option = {"after_steps": 3, "episodes": [1], "marker_dir": str(tmp_path)}
    env = FaultInjectionWrapper(gym.make("CartPole-v1"), **option)
    _episode(env, 5)  # episode 0: fine
    with pytest.raises(InjectedFault, match="episode 1 at step 3"):
        _episode(env, 5)
    assert crashed_episodes(tmp_path) == [1]
    # a restarted copy (counter from 0 again) passes episode 1 because the marker exists
    restarted = FaultInjectionWrapper(gym.make("CartPole-v1"), **option)
    _episode(restarted, 5)
    _episode(restarted, 5)


def test_unchosen_episodes_never_crash(tmp_path):
    env = FaultInjectionWrapper(gym.make("CartPole-v1"), 1, [5], str(tmp_path))
    for _ in range(3):
        _episode(env, 3)
    assert crashed_episodes(tmp_path) == []


@pytest.mark.parametrize(
    ("option", "message"),
    [
        ({"after_steps": 0, "episodes": [1], "marker_dir": "x"}, "after_steps"),
        ({"after_steps": 1, "episodes": 1, "marker_dir": "x"}, "episodes"),
        ({"after_steps": 1, "episodes": [1]}, "marker_dir"),
        ({"after_steps": 1, "episodes": [1], "marker_dir": "x", "when": 1}, "fault_injection.when"),
    ],
)
def test_bad_options_are_named(option, message):
    with pytest.raises(ValueError, match=message):
        validate_fault_config(option)


def test_the_experiment_env_strips_and_applies_the_option(tmp_path):
    config = {
        "max_episode_steps": 30,
        "fault_injection": {"after_steps": 2, "episodes": [0], "marker_dir": str(tmp_path)},
    }
    own, fault = split_env_config(config)
    assert "fault_injection" not in own and fault["after_steps"] == 2
    env = make_experiment_env("auv_ray/PathFollowing-v0", config)
    assert isinstance(env, FaultInjectionWrapper)
    with pytest.raises(InjectedFault):
        _episode(env, 3)
    clean = make_experiment_env("auv_ray/PathFollowing-v0", config, inject_faults=False)
    assert not isinstance(clean, FaultInjectionWrapper)
