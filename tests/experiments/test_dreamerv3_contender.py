"""RLlib's DreamerV3 as a sweep algorithm: a tiny sweep trains, checkpoints and evaluates it
(slow, a subprocess as a user starts it), and what it cannot take is refused in one line."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from auv_ray.compare import main as compare_main
from auv_ray.evaluate import main as evaluate_main
from auv_ray.experiments.sweeps import SweepConfigError, resolve_sweep
from auv_ray.experiments.value_checks import check_plan

SWEEP = """
description: DreamerV3 smoke test
env: auv_ray/MovingObstacles-v0
seeds: 1
checkpoint: {frequency: 1, num_to_keep: 2, at_end: true}
max_failures: 0
evaluation_episodes: 1
algorithms:
  dreamerv3:
    env_config:
      max_episode_steps: 100
      observation: {image: false, lidar: false, vector: true}
    env_runners: {num_env_runners: 0, num_envs_per_env_runner: 1, rollout_fragment_length: 2}
    training: {model_size: nano, training_ratio: 8, batch_size_B: 2, batch_length_T: 8,
               horizon_H: 3}
    reporting: {min_sample_timesteps_per_iteration: 50}
budgets:
  quick: {stop: {training_iteration: 2}}
"""
ENV = {
    **os.environ,
    "OMP_NUM_THREADS": "1",
    "SDL_VIDEODRIVER": "dummy",
    "WANDB_MODE": "disabled",
    "RAY_AUTH_MODE": "token",
    "RAY_USAGE_STATS_ENABLED": "0",
}
ENV.pop("RAY_ADDRESS", None)


def _sweep(tmp_path: Path, body: str = SWEEP) -> Path:
    path = tmp_path / "dv3_smoke.yaml"
    path.write_text(body)
    return path


def test_the_image_observation_is_refused_in_one_line(tmp_path):
    body = SWEEP.replace("{image: false, lidar: false, vector: true}", "{image: true}")
    with pytest.raises(SweepConfigError) as info:
        check_plan(resolve_sweep(str(_sweep(tmp_path, body))))
    message = str(info.value)
    assert "observation.vector' must be true" in message and "\n" not in message


def test_a_bad_model_size_is_refused_in_one_line(tmp_path):
    body = SWEEP.replace("model_size: nano", "model_size: huge")
    with pytest.raises(SweepConfigError, match=r"training\.model_size' = 'huge': must be one of"):
        check_plan(resolve_sweep(str(_sweep(tmp_path, body))))


def test_a_training_ratio_rllib_would_not_keep_is_refused_in_one_line(tmp_path):
    # ratio 8 x 1-step fragments = 8 replayed steps per sample, less than one B 2 x T 8 batch:
    # RLlib 2.60's DreamerV3 would run a whole batch (16) after every env step
    body = SWEEP.replace("rollout_fragment_length: 2", "rollout_fragment_length: 1")
    with pytest.raises(SweepConfigError) as info:
        check_plan(resolve_sweep(str(_sweep(tmp_path, body))))
    message = str(info.value)
    assert "training.training_ratio' = 8: RLlib's DreamerV3 would train at 16" in message
    assert "rollout_fragment_length 2)" in message and "\n" not in message
    check_plan(resolve_sweep(str(_sweep(tmp_path))))  # 8 x 2 = one batch per sample: kept
    check_plan(resolve_sweep("contenders"))  # the shipped budgets keep their ratios


@pytest.mark.slow
def test_rllib_trains_at_the_ratio_the_check_predicts():
    """RLlib's own DreamerV3 on Pendulum, nano: updates after 100 + 100 env steps."""
    import ray
    from ray.rllib.algorithms.dreamerv3 import DreamerV3Config

    def updates(ratio: float, fragment: int) -> int:
        config = (
            DreamerV3Config()
            .environment("Pendulum-v1")
            .env_runners(num_env_runners=0, rollout_fragment_length=fragment)
            .training(
                model_size="nano",
                training_ratio=ratio,
                batch_size_B=2,
                batch_length_T=8,
                horizon_H=3,
            )
            .reporting(min_sample_timesteps_per_iteration=100)
        )
        algo = config.build_algo()
        try:
            for _ in range(2):
                result = algo.train()
        finally:
            algo.stop()
        return int(result["num_grad_updates_lifetime"])

    ray.init(num_cpus=1, include_dashboard=False, log_to_driver=False)
    try:
        one_step, two_step = updates(8, 1), updates(8, 2)
    finally:
        ray.shutdown()
    # 16 random prefill steps, then 184 sampled: one batch of 16 after each 1-step fragment
    # (ratio 16, not 8), one after each 2-step fragment (ratio 8)
    assert one_step >= 180 and two_step <= 95, (one_step, two_step)


@pytest.mark.slow
def test_a_dreamerv3_sweep_trains_checkpoints_and_evaluates(tmp_path, capsys):
    storage = tmp_path / "results"
    proc = subprocess.run(
        [sys.executable, "-m", "auv_ray.tune", "--sweep", str(_sweep(tmp_path))]
        + ["--storage-path", str(storage)],
        env=ENV,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    (trial,) = [p for p in (storage / "dreamerv3").iterdir() if p.name.startswith("DreamerV3")]
    assert sorted(trial.glob("checkpoint_*")), "no checkpoint written"
    (metrics,) = (storage / "dreamerv3" / "evaluation").glob("*/metrics.json")
    assert json.loads(metrics.read_text())["episodes"] == 1  # the sweep's own evaluation

    out = tmp_path / "eval"
    assert evaluate_main(["--checkpoint", str(storage), "--episodes", "2", "--out", str(out)]) == 0
    assert "DreamerV3" in capsys.readouterr().out
    (report,) = out.glob("**/metrics.json")
    assert json.loads(report.read_text())["episodes"] == 2
    assert compare_main([str(storage), "--out", str(tmp_path / "cmp")]) == 0
    assert "| DreamerV3 | 1 |" in (tmp_path / "cmp" / "comparison.md").read_text()
