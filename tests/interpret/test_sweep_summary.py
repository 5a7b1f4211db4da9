"""The closing summary of a sweep, on a Tune-layout folder written here."""

from __future__ import annotations

import csv
import json
import pickle

from _evaluations import write_evaluation
from scipy import stats

from auv_ray.interpret.sweep_summary import SUMMARY_FILE, summary_markdown, write_summary


class PPO:  # the algorithm class a checkpoint pickles by reference
    pass


def _trial(experiment, name, seed, success_by_iteration, checkpoint_scores):
    """A trial folder: progress.csv, params.json, checkpoints and result.json with their scores."""
    trial = experiment / name
    trial.mkdir(parents=True)
    (trial / "params.json").write_text(json.dumps({"seed": seed}))
    with (trial / "progress.csv").open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(
            ["training_iteration", "num_env_steps_sampled_lifetime", "env_runners/success_rate"]
            + ["env_runners/collision_rate", "env_runners/episode_return_mean"]
        )
        for i, success in enumerate(success_by_iteration, start=1):
            writer.writerow([i, 1000 * i, success, 1 - success, 10.0 * i])
    rows = []
    for name_, score in checkpoint_scores.items():
        folder = trial / name_
        folder.mkdir()
        (folder / "rllib_checkpoint.json").write_text("{}")
        record = {"class": PPO, "ctor_args_and_kwargs": (({"env": "x"},), {})}
        (folder / "class_and_ctor_args.pkl").write_bytes(pickle.dumps(record))
        rows.append({"success_rate": score, "checkpoint_dir_name": name_})
    (trial / "result.json").write_text("\n".join(json.dumps(r) for r in rows))
    return trial


def test_the_summary_shows_each_trial_its_best_checkpoint_and_the_next_commands(
    tmp_path, monkeypatch
):
    monkeypatch.chdir(tmp_path)
    storage = tmp_path / "results" / "seeds"
    experiment = storage / "ppo"
    evaluated = _trial(
        experiment,
        "PPO_env_00000_0_seed=0",
        0,
        [0.2, 0.6],
        {"checkpoint_000000": 0.2, "checkpoint_000001": 0.6, "checkpoint_000002": 0.4},
    )
    _trial(experiment, "PPO_env_00001_1_seed=1", 1, [0.1, 0.3], {"checkpoint_000000": 0.3})
    successes = [True] * 7 + [False] * 3
    write_evaluation(evaluated, successes, [False] * 8 + [True] * 2, [100.0] * 7 + [-500.0] * 3)

    markdown = summary_markdown(
        "seeds", "quick", str(storage), {"ppo": experiment}, ["ppo: 2/2 trials finished"]
    )
    lines = markdown.splitlines()
    assert lines[0] == "# Sweep `seeds` at budget `quick`"
    assert "ppo: 2/2 trials finished" in lines
    wilson = stats.binomtest(7, 10).proportion_ci(0.95, method="wilson")
    evaluated_row = next(line for line in lines if line.startswith("| PPO | 0 |"))
    assert f"70 % [{100 * wilson.low:.0f}, {100 * wilson.high:.0f}]" in evaluated_row
    assert "| -80.0 | evaluation, 10 held-out episodes |" in evaluated_row
    assert "results/seeds/ppo/PPO_env_00000_0_seed=0/checkpoint_000001 |" in evaluated_row
    assert "| 2000 |" in evaluated_row  # env steps of the last iteration
    training_row = next(line for line in lines if line.startswith("| PPO | 1 |"))
    assert "| 30 % | 70 % | 20.0 | training means |" in training_row
    assert "python -m auv_ray.evaluate --checkpoint results/seeds --episodes 500" in markdown
    assert "python -m auv_ray.compare results/seeds" in markdown
    assert "tensorboard --logdir results/seeds" in markdown

    written = write_summary(str(storage), markdown)
    assert written == storage / SUMMARY_FILE and written.read_text() == markdown


def test_remote_storage_and_empty_experiments_give_the_commands_only(tmp_path):
    (tmp_path / "ppo").mkdir()  # an experiment whose trials reported nothing
    markdown = summary_markdown(
        "seeds", "full", "s3://bucket/seeds", {"ppo": tmp_path / "ppo"}, ["ppo: 0/2 finished"]
    )
    assert "| algorithm |" not in markdown
    assert "python -m auv_ray.compare s3://bucket/seeds" in markdown
    assert write_summary("s3://bucket/seeds", markdown) is None
