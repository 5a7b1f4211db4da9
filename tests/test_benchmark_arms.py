"""The learning benchmarks' arms are the sweep files' settings plus the changes they name."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

import ablation_arms  # noqa: E402
import ablation_runner  # noqa: E402

from auv_ray.experiments.sweeps import resolve_sweep  # noqa: E402


def _training(arm_name: str, task: str = "moving_obstacles") -> dict:
    return ablation_arms.ARMS_BY_NAME[arm_name].plan(ablation_arms.TASKS[task], eval_every=2000)


def test_the_arm_that_learned_is_the_shipped_cpu_settings():
    plan = _training("retnorm-entropy1e-2")
    (shipped,) = resolve_sweep("path_following", "full", algorithms=["dreamerv2"]).experiments
    # the ablation ran with no pretraining update and the default replay capacity
    differ = {"pretrain_updates", "replay_capacity"}
    assert {k: v for k, v in plan.training.items() if k not in differ} == {
        k: v for k, v in shipped.training.items() if k not in differ
    }
    assert plan.training["pretrain_updates"] == 0 and "replay_capacity" not in plan.training
    assert plan.training_episode_limits == shipped.training_episode_limits
    assert plan.env == "auv_ray/MovingObstacles-v0"


def test_current_is_the_base_with_the_settings_that_idled():
    plan = _training("current", "path_following")
    assert plan.training["actor_entropy"] == 1e-4 and plan.training["gamma"] == 0.995
    assert (plan.training["prefill_steps"], plan.training["train_every"]) == (5000, 10)
    assert "return_normalization" not in plan.training
    assert plan.training_episode_limits == {}  # the task's 2000-step training episodes
    assert plan.env_config == {"observation": {"image": False, "lidar": False, "vector": False}}


def test_a_change_to_the_shipped_block_reaches_the_arms(monkeypatch):
    from auv_ray.experiments import sweeps

    resolve = sweeps.resolve_sweep

    def with_other_lr(*args, **kwargs):
        plan = resolve(*args, **kwargs)
        for exp in plan.experiments:
            exp.training["world_model_lr"] = 1.0e-3
        return plan

    monkeypatch.setattr(sweeps, "resolve_sweep", with_other_lr)
    assert _training("probe").training["world_model_lr"] == 1.0e-3


@pytest.mark.parametrize("arm", [a.name for a in ablation_arms.ARMS])
def test_every_arm_builds_a_valid_config(arm):
    task = ablation_arms.TASKS["moving_obstacles_image"]
    config = ablation_runner.build_config(ablation_arms.ARMS_BY_NAME[arm], 0, 2000, task)
    config.validate()
    assert config.store_replay_in_checkpoint and config.env == "auv_ray/MovingObstacles-v0"
