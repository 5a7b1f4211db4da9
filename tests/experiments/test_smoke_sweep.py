"""End to end: the smoke sweep (both algorithms, 2 seeds, local Ray), a sweep interrupted by
SIGINT / SIGTERM and resumed, a fault-injected trial recovered by FailureConfig, and evaluation
of the resulting checkpoints. Each sweep runs as a subprocess, as a user would start it."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from auv_ray.evaluate import main as evaluate_main
from auv_ray.experiments.sweeps import SWEEP_DIR

pytestmark = pytest.mark.slow

ENV = {
    **os.environ,
    "OMP_NUM_THREADS": "1",
    "SDL_VIDEODRIVER": "dummy",
    "SDL_AUDIODRIVER": "dummy",
    "PYGAME_HIDE_SUPPORT_PROMPT": "1",
    "WANDB_MODE": "disabled",
    "RAY_AUTH_MODE": "token",  # Ray generates the local token itself
    "RAY_USAGE_STATS_ENABLED": "0",
}
ENV.pop("RAY_ADDRESS", None)
ENV.pop("WANDB_API_KEY", None)
SWEEP_TIMEOUT_S = 900  # generous: CI machines are often shared


def _tune(*args: str, **kwargs) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "auv_ray.tune", *args],
        env=ENV,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        **kwargs,
    )


def _finish(proc: subprocess.Popen, timeout_s: float = SWEEP_TIMEOUT_S) -> tuple[int, str]:
    try:
        out, _ = proc.communicate(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, _ = proc.communicate()
        pytest.fail(f"sweep did not finish in {timeout_s} s:\n{out[-3000:]}")
    return proc.returncode, out


def _trial_dirs(experiment: Path) -> list[Path]:
    return sorted(p for p in experiment.iterdir() if (p / "params.json").is_file())


def _iterations(trial: Path) -> list[int]:
    path = trial / "progress.csv"
    if not path.is_file():
        return []
    with path.open() as f:
        return [int(row["training_iteration"]) for row in csv.DictReader(f)]


def _rows(trial: Path) -> list[dict]:
    return [json.loads(line) for line in (trial / "result.json").read_text().splitlines()]


def _checkpoints(trial: Path) -> set[str]:
    return {p.name for p in trial.glob("checkpoint_*")}


def _derived_sweep(tmp_path: Path, name: str, edit) -> Path:
    """A copy of the smoke sweep, changed by ``edit(raw_dict)``, written to ``tmp_path``."""
    raw = yaml.safe_load((SWEEP_DIR / "smoke.yaml").read_text())
    raw["evaluation_episodes"] = 0
    edit(raw)
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(raw))
    return path


@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory):
    storage = tmp_path_factory.mktemp("smoke") / "results"
    # W&B offline: no network, no API key; one offline run per trial
    code, out = _finish(
        _tune("--sweep", "smoke", "--storage-path", str(storage), "--wandb", "offline")
    )
    assert code == 0, out[-4000:]
    return storage, out


def test_smoke_sweep_runs_both_algorithms_to_their_stop(smoke_run):
    storage, out = smoke_run
    stop = yaml.safe_load((SWEEP_DIR / "smoke.yaml").read_text())["budgets"]["quick"]["stop"]
    for algorithm in ("dreamerv2", "ppo"):
        trials = _trial_dirs(storage / algorithm)
        assert len(trials) == 2, algorithm
        seeds = set()
        for trial in trials:
            params = json.loads((trial / "params.json").read_text())
            seeds.add(params["seed"])
            assert params["env"] == "auv_ray/MovingObstacles-v0"
            assert _iterations(trial) == list(range(1, stop["training_iteration"] + 1))
            assert _checkpoints(trial), trial
            assert list(trial.glob("events.out.tfevents.*")), "no TensorBoard file"
            assert list(trial.glob("wandb/offline-run-*/run-*.wandb")), "no W&B offline run"
            last = _rows(trial)[-1]
            assert last["node_id"]
            assert "success_rate" in last and "collision_rate" in last
            assert last["num_env_steps_sampled_lifetime"] > 0
        assert seeds == {0, 1}
        assert (storage / algorithm / "sweep_plan.json").is_file()
        # the sweep's final evaluation of every trial's best checkpoint
        reports = sorted((storage / algorithm / "evaluation").glob("*/metrics.json"))
        assert {p.parent.name for p in reports} == {t.name for t in trials}
        assert all(json.loads(p.read_text())["episodes"] == 2 for p in reports)
    # Episodes of 200 steps finish within the run: the env-runner metrics exist.
    ppo_rows = [r for t in _trial_dirs(storage / "ppo") for r in _rows(t)]
    runner_keys = set().union(*(r["env_runners"] for r in ppo_rows))
    assert {"success_rate", "collision_rate", "progress_mean", "cross_track_error_m_mean"} <= (
        runner_keys
    )
    # the console reporter's table, with its metric columns, for both experiments
    assert "success" in out and "collision" in out and "return" in out
    assert "| DreamerV2_seed=0" in out and "| PPO_seed=0" in out


def test_the_sweep_ends_with_its_summary_table_and_next_commands(smoke_run):
    storage, out = smoke_run
    summary = (storage / "summary.md").read_text()
    assert summary in out  # printed at the end and written to <storage>/summary.md
    rows = [line for line in summary.splitlines() if line.startswith(("| DreamerV2 |", "| PPO |"))]
    assert len(rows) == 4  # two seeds per algorithm
    for row in rows:  # the smoke sweep evaluates every trial: evaluation numbers, a checkpoint
        assert "evaluation, 2 held-out episodes" in row
        assert "/checkpoint_" in row
    assert f"python -m auv_ray.compare {storage}" in summary
    assert f"python -m auv_ray.evaluate --checkpoint {storage}" in summary
    assert f"tensorboard --logdir {storage}" in summary


def _check_report(report: Path, episodes: int, seed: int) -> dict:
    metrics = json.loads((report / "metrics.json").read_text())
    assert metrics["episodes"] == episodes and metrics["seed"] == seed
    with (report / "episodes.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert [int(e["seed"]) for e in rows] == list(range(seed, seed + episodes))
    success = metrics["metrics"]["success_rate"]
    assert success["value"] == pytest.approx(sum(int(e["success"]) for e in rows) / episodes)
    assert success["ci95"][0] <= success["value"] <= success["ci95"][1]
    mean_length = sum(int(e["length"]) for e in rows) / episodes
    assert metrics["metrics"]["episode_length_mean"]["value"] == pytest.approx(mean_length)
    # The smoke sweep trains on 200-step episodes; evaluations run the task as defined.
    assert metrics["removed_training_episode_limits"] == {"max_episode_steps": 200}
    assert all(1 <= int(e["length"]) <= 2000 for e in rows)
    assert (report / "trajectories" / "episode_000.png").stat().st_size > 1000
    assert "success rate" in (report / "summary.md").read_text()
    return metrics["metrics"]


def test_evaluate_the_smoke_checkpoints_is_reproducible(smoke_run, tmp_path):
    storage, _ = smoke_run
    args = ["--episodes", "3", "--seed", "7", "--render", "1"]
    # the whole sweep folder: the best trial of each algorithm, episodes in this process
    code = evaluate_main(
        ["--checkpoint", str(storage), *args, "--out", str(tmp_path / "all"), "--workers", "1"]
    )
    assert code == 0
    reports = {
        p.parent.name.split("_")[0]: p.parent for p in (tmp_path / "all").glob("*/metrics.json")
    }
    assert set(reports) == {"DreamerV2", "PPO"}
    first = {name: _check_report(report, 3, 7) for name, report in reports.items()}
    # same seed again: PPO spread over 2 worker processes, DreamerV2 (stateful) in this process
    for name, folder, workers in (("PPO", "ppo", "2"), ("DreamerV2", "dreamerv2", "1")):
        out = tmp_path / name
        code = evaluate_main(
            ["--checkpoint", str(storage / folder), *args, "--out", str(out), "--workers", workers]
        )
        assert code == 0
        assert _check_report(out, 3, 7) == first[name], f"{name}: same seed, different numbers"


def test_evaluate_rejects_a_foreign_path(tmp_path, capsys):
    (tmp_path / "notes.txt").write_text("not a checkpoint")
    assert evaluate_main(["--checkpoint", str(tmp_path)]) == 2
    assert evaluate_main(["--checkpoint", str(tmp_path / "missing")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[0].startswith("error: ") and "not an RLlib checkpoint" in err[0]
    assert err[1].startswith("error: checkpoint path does not exist")


def _long_ppo_sweep(tmp_path: Path) -> Path:
    def edit(raw):
        del raw["algorithms"]["dreamerv2"]
        # Iterations of at least 4 s, so that on a fast, idle machine the signal still lands
        # while most of the 6 iterations are left (PPO's smoke iteration alone takes < 1 s).
        raw["algorithms"]["ppo"]["reporting"] = {"min_time_s_per_iteration": 4}
        raw["checkpoint"] = {"frequency": 1, "num_to_keep": 50, "at_end": True}
        raw["budgets"]["quick"]["stop"] = {"training_iteration": 6}

    return _derived_sweep(tmp_path, "interruptible", edit)


def _wait_for_iterations(experiment: Path, at_least: int, proc: subprocess.Popen) -> None:
    deadline = time.monotonic() + SWEEP_TIMEOUT_S
    while time.monotonic() < deadline:
        assert proc.poll() is None, "the sweep ended before it could be interrupted"
        trials = _trial_dirs(experiment) if experiment.is_dir() else []
        if len(trials) == 2 and all(len(_iterations(t)) >= at_least for t in trials):
            return
        time.sleep(1.0)
    proc.kill()
    pytest.fail("the sweep made no progress")


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["sigint", "sigterm"])
def test_interrupted_sweep_resumes_without_losing_work(tmp_path, signum):
    sweep = _long_ppo_sweep(tmp_path)
    storage = tmp_path / "results"
    args = ["--sweep", str(sweep), "--storage-path", str(storage)]
    proc = _tune(*args)
    _wait_for_iterations(storage / "ppo", 1, proc)
    proc.send_signal(signum)
    code, out = _finish(proc)
    assert code == 130, out[-3000:]
    assert "--resume" in out
    before = {t.name: (_iterations(t), _checkpoints(t)) for t in _trial_dirs(storage / "ppo")}
    assert any(its[-1] < 6 for its, _ in before.values()), "nothing was left to resume"

    code, out = _finish(_tune(*args, "--resume"))
    assert code == 0, out[-3000:]
    for trial in _trial_dirs(storage / "ppo"):
        iterations_before, checkpoints_before = before[trial.name]
        iterations_after = _iterations(trial)
        assert iterations_after[-1] == 6
        assert set(iterations_before) <= set(iterations_after), "finished iterations were lost"
        assert checkpoints_before <= _checkpoints(trial), "checkpoints were lost"
        # resumed from its checkpoint, not restarted: every iteration 1..6 is present
        assert set(iterations_after) == set(range(1, 7))


def test_resume_is_required_to_reuse_a_results_folder(smoke_run):
    storage, _ = smoke_run
    code, out = _finish(_tune("--sweep", "smoke", "--storage-path", str(storage)), 120)
    assert code == 2 and "pass --resume" in out
    # a finished sweep resumes immediately without redoing trials
    before = {t: _iterations(t) for t in _trial_dirs(storage / "ppo")}
    code, out = _finish(_tune("--sweep", "smoke", "--storage-path", str(storage), "--resume"))
    assert code == 0, out[-3000:]
    assert {t: _iterations(t) for t in before} == before


def test_fault_injected_trial_recovers_from_its_checkpoint(tmp_path):
    markers = tmp_path / "faults"

    def edit(raw):
        del raw["algorithms"]["dreamerv2"]
        raw["seeds"] = 1
        raw["checkpoint"] = {"frequency": 1, "num_to_keep": 50, "at_end": True}
        raw["budgets"]["quick"]["stop"] = {"training_iteration": 4}
        ppo = raw["algorithms"]["ppo"]
        ppo["env_config"]["max_episode_steps"] = 40
        # 400 steps per iteration, episodes of at most 40 steps: episode 12 is in iteration 2+
        ppo["env_config"]["fault_injection"] = {
            "after_steps": 5,
            "episodes": [12],
            "marker_dir": str(markers),
        }

    sweep = _derived_sweep(tmp_path, "faulty", edit)
    storage = tmp_path / "results"
    code, out = _finish(_tune("--sweep", str(sweep), "--storage-path", str(storage)))
    assert code == 0, out[-3000:]
    assert (markers / "episode_12").is_file(), "the fault was never injected"
    (trial,) = _trial_dirs(storage / "ppo")
    rows = _rows(trial)
    assert rows[-1]["training_iteration"] == 4
    # after the restart the trial continued from a checkpoint instead of from scratch
    restored = [r for r in rows if r["iterations_since_restore"] < r["training_iteration"]]
    assert restored, "the trial was not restored from a checkpoint"
