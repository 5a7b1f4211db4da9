"""``training_episode_limits``: merged into the training env's config only, checked by name."""

from __future__ import annotations

import pytest

from auv_ray.experiments.runner import describe, trial_config
from auv_ray.experiments.sweeps import SweepConfigError, resolve_sweep

SWEEP = """
env: auv_ray/PathFollowing-v0
seeds: 1
algorithms:
  ppo:
    env_config: {observation: {vector: true, image: false}}
    training: {lr: 1.0e-3}
    training_episode_limits: LIMITS
  dreamerv2:
    env_config: {observation: {vector: true, image: false}}
    training: {model_size: nano}
budgets:
  quick: {stop: {training_iteration: 1}}
"""


def _plan(tmp_path, limits: str):
    path = tmp_path / "limits.yaml"
    path.write_text(SWEEP.replace("LIMITS", limits))
    return resolve_sweep(str(path), "quick", storage_path=tmp_path / "results")


def test_the_limits_reach_the_training_env_of_their_algorithm_only(tmp_path):
    plan = _plan(tmp_path, "{max_episode_steps: 300, min_cumulative_reward: -500}")
    ppo, dreamer = plan.experiments
    assert ppo.training_episode_limits == {"max_episode_steps": 300, "min_cumulative_reward": -500}
    assert "max_episode_steps" not in ppo.env_config  # what evaluations start from
    trained_on = trial_config(ppo, ppo.trials()[0]).env_config
    assert trained_on["max_episode_steps"] == 300 and trained_on["min_cumulative_reward"] == -500
    assert trained_on["observation"] == {"vector": True, "image": False}
    assert dreamer.training_episode_limits == {}
    assert "max_episode_steps" not in trial_config(dreamer, dreamer.trials()[0]).env_config
    assert "training-only episode limits" in describe(plan, cpus_available=2)


def test_either_limit_alone_is_allowed(tmp_path):
    (ppo, _) = _plan(tmp_path, "{max_episode_steps: 300}").experiments
    assert ppo.training_env_config["max_episode_steps"] == 300
    assert "min_cumulative_reward" not in ppo.training_env_config


@pytest.mark.parametrize(
    ("limits", "message"),
    [
        ("{max_steps: 300}", "unknown key 'limits[quick].algorithms.ppo.training_episode_limits"),
        ("{max_episode_steps: 0}", "training_episode_limits.max_episode_steps' must be an integer"),
        (
            "{max_episode_steps: 2.5}",
            "training_episode_limits.max_episode_steps' must be an integer",
        ),
        ("{min_cumulative_reward: 10}", "training_episode_limits.min_cumulative_reward' must be"),
        ("{min_cumulative_reward: low}", "training_episode_limits.min_cumulative_reward' must be"),
        ("300", "training_episode_limits' must be a mapping"),
        ("{max_episode_steps: 5000000}", "training_episode_limits"),
    ],
)
def test_bad_limits_are_rejected_naming_the_key(tmp_path, limits, message):
    with pytest.raises(SweepConfigError, match="training_episode_limits") as info:
        _plan(tmp_path, limits)
    assert message in str(info.value)
