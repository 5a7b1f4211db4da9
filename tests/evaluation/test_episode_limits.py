"""Evaluations run the task as defined: a checkpoint's training-only episode limits are removed."""

from __future__ import annotations

import json
import pickle
from pathlib import Path

from auv_ray.envs.config import default_config
from auv_ray.evaluation.checkpoints import MODULE_SUBDIR, find_checkpoints
from auv_ray.evaluation.evaluator import evaluate_checkpoint
from auv_ray.experiments.environments import create_env, evaluation_env_config

PATH_FOLLOWING = "auv_ray/PathFollowing-v0"
VECTOR = {"observation": {"image": False, "vector": True}}
TRAINING_LIMITS = {"max_episode_steps": 5, "min_cumulative_reward": -1.0}


class PPO:  # the algorithm class pickled by reference in a checkpoint
    pass


def _ppo_checkpoint(folder: Path, env_config: dict) -> Path:
    """A real (untrained) PPO RLModule, in the folder layout of an RLlib checkpoint."""
    from ray.rllib.algorithms.ppo.torch.default_ppo_torch_rl_module import (
        DefaultPPOTorchRLModule,
    )
    from ray.rllib.core.rl_module.rl_module import RLModuleSpec

    env = create_env(PATH_FOLLOWING, env_config)
    module = RLModuleSpec(
        module_class=DefaultPPOTorchRLModule,
        observation_space=env.observation_space,
        action_space=env.action_space,
        model_config={"fcnet_hiddens": [8], "vf_share_layers": True},
    ).build()
    module.save_to_path(str(folder / MODULE_SUBDIR))
    (folder / "rllib_checkpoint.json").write_text("{}")
    config = {"env": PATH_FOLLOWING, "env_config": env_config}
    record = {"class": PPO, "ctor_args_and_kwargs": ((config,), {})}
    (folder / "class_and_ctor_args.pkl").write_bytes(pickle.dumps(record))
    return folder


def test_evaluation_config_drops_only_the_episode_limits():
    config = {**VECTOR, **TRAINING_LIMITS, "fault_injection": {"after_steps": 1}}
    evaluated, removed = evaluation_env_config(config)
    assert removed == TRAINING_LIMITS
    assert evaluated == {**VECTOR, "fault_injection": {"after_steps": 1}}
    assert evaluation_env_config(VECTOR) == (VECTOR, {})


def test_a_checkpoint_trained_on_short_episodes_is_evaluated_on_the_whole_task(tmp_path):
    checkpoint = _ppo_checkpoint(tmp_path / "checkpoint_000000", {**VECTOR, **TRAINING_LIMITS})
    (info,) = find_checkpoints(checkpoint)
    result = evaluate_checkpoint(info, tmp_path / "report", episodes=1, render=0, num_workers=1)
    # the training env would have ended this episode after 5 steps or below a return of -1
    (record,) = result.records
    assert record.outcome.length > TRAINING_LIMITS["max_episode_steps"]
    assert result.removed_training_episode_limits == TRAINING_LIMITS
    metrics = json.loads((tmp_path / "report" / "metrics.json").read_text())
    assert metrics["removed_training_episode_limits"] == TRAINING_LIMITS
    task = default_config()
    assert metrics["episode_limits"] == {
        "max_episode_steps": task["max_episode_steps"],
        "min_cumulative_reward": task["min_cumulative_reward"],
    }
    assert "max_episode_steps" not in metrics["env_config"]
    summary = (tmp_path / "report" / "summary.md").read_text()
    assert "training-only episode limits (max_episode_steps 5, min_cumulative_reward -1)" in summary
    assert f"{task['max_episode_steps']} steps" in summary
