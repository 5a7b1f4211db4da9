"""compare and imagine on a real (tiny) Tune sweep of both algorithms, run once per module."""

import csv
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from PIL import Image

from auv_ray import compare, imagine

pytestmark = pytest.mark.slow

TINY_SWEEP = {
    "description": "two iterations of both algorithms, two seeds (interpretability tests)",
    "env": "auv_ray/MovingObstacles-v0",
    "seeds": 2,
    "checkpoint": {"frequency": 1, "num_to_keep": 2, "at_end": True},
    "max_failures": 0,
    "max_concurrent_trials": 2,
    "algorithms": {
        "dreamerv2": {
            "env_config": {
                "max_episode_steps": 100,
                "observation": {"image": True, "lidar": False, "vector": False},
            },
            "env_runners": {
                "num_env_runners": 0,
                "num_envs_per_env_runner": 1,
                "rollout_fragment_length": 10,
            },
            "training": {
                "model_size": "nano",
                "batch_size_B": 2,
                "batch_length_L": 8,
                "horizon_H": 5,
                "prefill_steps": 32,
                "training_ratio": 16,
                "replay_capacity": 2000,
            },
            "reporting": {"min_sample_timesteps_per_iteration": 20},
        },
        "ppo": {
            "env_config": {
                "max_episode_steps": 100,
                "observation": {"image": False, "lidar": False, "vector": True},
            },
            "env_runners": {"num_env_runners": 0, "num_envs_per_env_runner": 1},
            "training": {
                "lr": 3.0e-4,
                "train_batch_size_per_learner": 200,
                "minibatch_size": 100,
                "num_epochs": 1,
            },
            "model": {"fcnet_hiddens": [16]},
        },
    },
    "budgets": {
        "quick": {"stop": {"training_iteration": 2}},
        "full": {"stop": {"training_iteration": 2}},
    },
}


@pytest.fixture(scope="module")
def sweep_dir(tmp_path_factory):
    root = tmp_path_factory.mktemp("sweep")
    sweep_file = root / "tiny.yaml"
    sweep_file.write_text(yaml.safe_dump(TINY_SWEEP))
    results = root / "results"
    env = {
        **os.environ,
        "OMP_NUM_THREADS": "1",
        "WANDB_MODE": "disabled",
        "RAY_AUTH_MODE": "token",  # Ray generates the local token itself
        "RAY_USAGE_STATS_ENABLED": "0",
        "SDL_VIDEODRIVER": "dummy",
        "SDL_AUDIODRIVER": "dummy",
    }
    completed = subprocess.run(
        [
            sys.executable,
            "-m",
            "auv_ray.tune",
            "--sweep",
            str(sweep_file),
            "--budget",
            "quick",
            "--storage-path",
            str(results),
        ],
        env=env,
        capture_output=True,
        text=True,
        timeout=400,
    )
    assert completed.returncode == 0, completed.stdout[-3000:] + completed.stderr[-3000:]
    return results


def _trial(sweep_dir: Path, algorithm: str) -> Path:
    return sorted(
        p.parent for p in sweep_dir.rglob("progress.csv") if p.parent.name.startswith(algorithm)
    )[0]


def test_compare_reads_both_algorithms_of_the_real_sweep(sweep_dir, tmp_path):
    summary = compare.run(sweep_dir, tmp_path)
    assert set(summary["algorithms"]) == {"DreamerV2", "PPO"}
    for entry in summary["algorithms"].values():
        assert entry["n_trials"] == 2 and sorted(entry["seeds"]) == [0, 1]
        assert entry["env_steps"]["mean"] > 0 and entry["time_total_s"]["mean"] > 0
    for row in summary["trials"]:
        with (
            sweep_dir / row["algorithm"].lower() / row["trial"] / "progress.csv"
        ).open() as handle:
            last = list(csv.DictReader(handle))[-1]
        assert row["iterations"] == 2 == int(last["training_iteration"])
        assert row["env_steps"] == float(last["num_env_steps_sampled_lifetime"])
    with Image.open(tmp_path / "learning_curves.png") as image:
        assert image.size == (1350, 378)


def test_imagine_writes_pictures_and_errors_of_context_plus_horizon(sweep_dir, tmp_path):
    code = imagine.main(
        [
            "--checkpoint",
            str(_trial(sweep_dir, "DreamerV2")),
            "--env",
            "auv_ray/PathFollowing-v0",
            "--context",
            "3",
            "--horizon",
            "7",
            "--episodes",
            "2",
            "--seed",
            "5",
            "--out",
            str(tmp_path),
        ]
    )
    assert code == 0
    for episode in (0, 1):
        folder = tmp_path / f"episode_{episode}"
        rows = list(csv.DictReader((folder / "errors.csv").open()))
        assert len(rows) == 3 + 7
        assert [r["phase"] for r in rows] == ["context"] * 3 + ["imagined"] * 7
        assert all(float(r["image_mse"]) > 0 and float(r["dense_mse"]) >= 0 for r in rows)
        with Image.open(folder / "truth_vs_prediction.gif") as gif:
            assert gif.n_frames == 10
        with Image.open(folder / "strip.png") as strip:
            assert strip.height == 16 + 3 * (64 * 3 + 2)
        assert (folder / "dense.png").stat().st_size > 0
    summary_rows = list(csv.DictReader((tmp_path / "error_vs_horizon.csv").open()))
    assert len(summary_rows) == 10 and all(r["episodes"] == "2" for r in summary_rows)
    summary = (tmp_path / "summary.md").read_text()
    assert "| image MSE, world model |" in summary and "| image MSE, nothing there |" in summary
    assert "| path recall |" in summary and "| static obstacle seen recall |" in summary
    classes = list(csv.DictReader((tmp_path / "classes_vs_horizon.csv").open()))
    assert len(classes) == 10 and "vessel_obstacle_new_recall" in classes[0]


def test_imagine_same_seed_same_pictures(sweep_dir, tmp_path):
    args = [
        "--checkpoint",
        str(_trial(sweep_dir, "DreamerV2")),
        "--env",
        "auv_ray/PathFollowing-v0",
        "--context",
        "2",
        "--horizon",
        "3",
        "--episodes",
        "1",
    ]
    assert imagine.main(args + ["--out", str(tmp_path / "a")]) == 0
    assert imagine.main(args + ["--out", str(tmp_path / "b")]) == 0
    assert (tmp_path / "a/episode_0/errors.csv").read_text() == (
        tmp_path / "b/episode_0/errors.csv"
    ).read_text()


def test_imagine_rejects_a_ppo_checkpoint_and_bad_paths(sweep_dir, tmp_path, capsys):
    assert (
        imagine.main(["--checkpoint", str(_trial(sweep_dir, "PPO")), "--out", str(tmp_path)]) == 2
    )
    err = capsys.readouterr().err
    assert (
        "holds a PPO policy; imagine needs a DreamerV2 checkpoint" in err and err.count("\n") == 1
    )
    assert imagine.main(["--checkpoint", str(tmp_path / "nope"), "--out", str(tmp_path)]) == 2
    assert "checkpoint path does not exist" in capsys.readouterr().err
    assert imagine.main(["--checkpoint", str(tmp_path), "--out", str(tmp_path)]) == 2
    assert "is not an RLlib checkpoint" in capsys.readouterr().err
