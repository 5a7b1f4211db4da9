"""Bad DreamerV2 and PPO values are refused before anything starts: one line naming the sweep
file, the dotted key, the value and what is allowed, exit code 2, nothing written."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from auv_ray.tune import main

REPO = Path(__file__).resolve().parents[2]
SMOKE = (REPO / "tune_configs" / "smoke.yaml").read_text()


def _sweep(tmp_path: Path, *edits: tuple[str, str]) -> Path:
    """The smoke sweep with ``(old, new)`` text replacements, written as ``bad.yaml``."""
    text = SMOKE
    for old, new in edits:
        assert old in text, old
        text = text.replace(old, new, 1)
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    return path


def _refusal(path: Path, capsys, *extra: str) -> str:
    """Run the CLI on ``path``; assert exit 2 and return its one error line."""
    code = main(["--sweep", str(path), *extra])
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert code == 2
    assert len(err) == 1 and err[0].startswith(f"error: {path}: "), err
    return err[0]


PPO = "'bad[quick].algorithms.ppo.training."


@pytest.mark.parametrize(
    ("edit", "expected"),
    [
        (("lr: 3.0e-4", "lr: -1.0"), PPO + "lr' = -1.0: must be a number > 0"),
        (("num_epochs: 1", "num_epochs: -3"), PPO + "num_epochs' = -3: must be an integer >= 1"),
        (("num_epochs: 1", "num_epochs: 1.5"), PPO + "num_epochs' = 1.5: must be an integer"),
        (
            ("minibatch_size: 100", "minibatch_size: 0"),
            PPO + "minibatch_size' = 0: must be an integer >= 1",
        ),
        (
            ("train_batch_size_per_learner: 400", "train_batch_size_per_learner: true"),
            PPO + "train_batch_size_per_learner' = True: must be an integer >= 1",
        ),
        (
            ("minibatch_size: 100", "minibatch_size: 800"),
            PPO + "minibatch_size' = 800: must be <= train_batch_size_per_learner (400)",
        ),
        (("num_epochs: 1", "num_epochs: 1\n      gamma: 0.0"), PPO + "gamma' = 0.0: must be a "),
        (("num_epochs: 1", "num_epochs: 1\n      gamma: 1.5"), "must be a number in (0, 1]"),
        (("num_epochs: 1", "num_epochs: 1\n      lambda_: -0.1"), "must be a number in [0, 1]"),
        (
            ("num_epochs: 1", "num_epochs: 1\n      clip_param: 0.0"),
            PPO + "clip_param' = 0.0: must be a number > 0",
        ),
    ],
)
def test_a_bad_ppo_value_is_refused_in_one_line(tmp_path, capsys, edit, expected):
    line = _refusal(_sweep(tmp_path, edit), capsys, "--algo", "ppo", "--dry-run")
    assert expected in line


DREAMER = "'bad[quick].algorithms.dreamerv2."


@pytest.mark.parametrize(
    ("edit", "expected"),
    [
        (
            ("horizon_H: 5", "horizon_H: 5\n      kl_balance: 2.0"),
            DREAMER + "training.kl_balance' = 2.0: must be a number in [0, 1]",
        ),
        (("horizon_H: 5", "horizon_H: 1"), DREAMER + "training.horizon_H' = 1: must be an integer"),
        (
            ("model_size: nano", "model_size: huge"),
            DREAMER + "training.model_size' = 'huge': must be one of nano, small, thesis",
        ),
        (
            ("replay_capacity: 5000", "replay_capacity: 5000\n    search_space: {gamma: [0.9, 0]}"),
            DREAMER + "search_space.gamma' = 0: must be a number in (0, 1]",
        ),
        (  # settings that only clash together: DreamerV2Config.validate() names them
            ("prefill_steps: 64", "prefill_steps: 10"),
            DREAMER + "training': DreamerV2Config: prefill_steps=10 must be >= batch_size_B",
        ),
    ],
)
def test_a_bad_dreamer_value_is_refused_in_one_line(tmp_path, capsys, edit, expected):
    line = _refusal(_sweep(tmp_path, edit), capsys, "--algo", "dreamerv2", "--dry-run")
    assert expected in line


def test_a_real_run_refuses_before_ray_starts_and_writes_nothing(tmp_path, capsys):
    import ray

    storage = tmp_path / "results"
    path = _sweep(tmp_path, ("lr: 3.0e-4", "lr: -1.0"))
    line = _refusal(path, capsys, "--storage-path", str(storage))
    assert PPO + "lr' = -1.0" in line
    assert not storage.exists() and not ray.is_initialized()


def test_the_shipped_sweeps_pass_the_checks(capsys):
    assert main(["--sweep", "smoke", "--dry-run"]) == 0
    assert "error" not in capsys.readouterr().err


def test_the_command_line_prints_the_refusal_alone(tmp_path):
    """As a user sees it: stderr is the one line (RLlib's start-up notices held back)."""
    path = _sweep(tmp_path, ("horizon_H: 5", "horizon_H: 5\n      kl_balance: 2.0"))
    done = subprocess.run(
        [sys.executable, "-m", "auv_ray.tune", "--sweep", str(path), "--dry-run"],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=REPO,
        env={**os.environ, "PYTHONPATH": str(REPO)},
    )
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == [
        f"error: {path}: 'bad[quick].algorithms.dreamerv2.training.kl_balance' = 2.0: "
        "must be a number in [0, 1]"
    ]
    assert done.stdout == ""
