"""Finding checkpoints: algorithm checkpoint, trial folder (best by success rate), sweep folder."""

from __future__ import annotations

import json
import pickle
from pathlib import Path

import pytest

from auv_ray.evaluation.checkpoints import (
    MODULE_SUBDIR,
    CheckpointNotFoundError,
    find_checkpoints,
)


class PPO:  # stands in for the algorithm class pickled by reference
    pass


class DreamerV2:
    pass


def _checkpoint(folder: Path, algorithm=PPO, env="auv_ray/MovingObstacles-v0") -> Path:
    (folder / MODULE_SUBDIR).mkdir(parents=True)
    (folder / "rllib_checkpoint.json").write_text("{}")
    config = {"env": env, "env_config": {"observation": {"vector": True}}}
    record = {"class": algorithm, "ctor_args_and_kwargs": ((config,), {})}
    (folder / "class_and_ctor_args.pkl").write_bytes(pickle.dumps(record))
    return folder


def _trial(folder: Path, scores: dict[str, float | None], algorithm=PPO) -> Path:
    folder.mkdir(parents=True)
    (folder / "params.json").write_text("{}")
    rows = []
    for i, (name, score) in enumerate(scores.items()):
        _checkpoint(folder / name, algorithm)
        rows.append(
            {"training_iteration": i + 1, "success_rate": score, "checkpoint_dir_name": name}
        )
    rows.append(
        {"training_iteration": len(rows) + 1, "success_rate": 1.0, "checkpoint_dir_name": None}
    )
    (folder / "result.json").write_text("\n".join(json.dumps(r) for r in rows))
    return folder


def test_an_algorithm_checkpoint_is_used_as_is(tmp_path):
    (info,) = find_checkpoints(_checkpoint(tmp_path / "ckpt"))
    assert info.path == tmp_path / "ckpt" and info.module_path == tmp_path / "ckpt" / MODULE_SUBDIR
    assert info.algorithm == "PPO" and info.env_id == "auv_ray/MovingObstacles-v0"
    assert info.env_config == {"observation": {"vector": True}}


def test_a_trial_folder_gives_its_best_checkpoint_nan_ranked_lowest(tmp_path):
    trial = _trial(
        tmp_path / "PPO_seed=0",
        {"checkpoint_000000": None, "checkpoint_000001": 0.6, "checkpoint_000002": 0.4},
    )
    (info,) = find_checkpoints(trial)
    assert info.path.name == "checkpoint_000001" and info.score == 0.6
    assert info.trial == "PPO_seed=0"


def test_ties_go_to_the_latest_checkpoint(tmp_path):
    trial = _trial(tmp_path / "t", {"checkpoint_000000": 0.5, "checkpoint_000001": 0.5})
    assert find_checkpoints(trial)[0].path.name == "checkpoint_000001"


def test_a_sweep_folder_gives_the_best_trial_of_each_algorithm_or_all(tmp_path):
    _trial(tmp_path / "ppo" / "PPO_a", {"checkpoint_000000": 0.2})
    _trial(tmp_path / "ppo" / "PPO_b", {"checkpoint_000000": 0.7})
    _trial(tmp_path / "dreamerv2" / "D_a", {"checkpoint_000000": 0.1}, DreamerV2)
    best = find_checkpoints(tmp_path)
    assert [(i.algorithm, i.trial) for i in best] == [("DreamerV2", "D_a"), ("PPO", "PPO_b")]
    assert len(find_checkpoints(tmp_path, trials="all")) == 3


def test_missing_and_foreign_paths_get_one_line_errors(tmp_path):
    with pytest.raises(CheckpointNotFoundError, match="does not exist"):
        find_checkpoints(tmp_path / "nope")
    (tmp_path / "foreign").mkdir()
    (tmp_path / "foreign" / "model.pt").write_text("x")
    with pytest.raises(CheckpointNotFoundError, match="not an RLlib checkpoint") as info:
        find_checkpoints(tmp_path / "foreign")
    assert "\n" not in str(info.value)


def test_relative_paths_are_made_absolute(tmp_path, monkeypatch):
    _trial(tmp_path / "sweep" / "ppo" / "PPO_a", {"checkpoint_000000": 0.2})
    monkeypatch.chdir(tmp_path)
    (info,) = find_checkpoints("sweep")
    assert info.module_path.is_absolute() and info.module_path.is_dir()


class _RunsOnLoad:
    """A pickle payload that touches a file when unpickled, as any pickled code could."""

    def __init__(self, marker: Path):
        self.marker = marker

    def __reduce__(self):
        return (Path.touch, (self.marker,))


def test_loading_a_checkpoint_runs_its_pickled_code_as_the_docs_warn(tmp_path):
    folder = _checkpoint(tmp_path / "ckpt")
    marker = tmp_path / "ran"
    record = {"class": PPO, "ctor_args_and_kwargs": (({"env": "x"},), {}), "x": _RunsOnLoad(marker)}
    (folder / "class_and_ctor_args.pkl").write_bytes(pickle.dumps(record))
    find_checkpoints(folder)
    assert marker.exists()
    page = (Path(__file__).parents[2] / "docs" / "evaluation.md").read_text()
    warning = page.split("## A checkpoint is code", 1)[1].split("\n## ", 1)[0]
    assert "A checkpoint is code: trust it like a script." in warning


def test_checkpoint_score_is_read_before_the_success_rate(tmp_path):
    """Training episodes cut short: success 0 everywhere, progress breaks the tie."""
    trial = tmp_path / "t"
    _trial(trial, {"checkpoint_000000": 0.0, "checkpoint_000001": 0.0})
    rows = [json.loads(line) for line in (trial / "result.json").read_text().splitlines()]
    rows[0]["checkpoint_score"], rows[1]["checkpoint_score"] = 0.0004, 0.0001
    (trial / "result.json").write_text("\n".join(json.dumps(r) for r in rows))
    (info,) = find_checkpoints(trial)
    assert info.path.name == "checkpoint_000000" and info.score == 0.0004
