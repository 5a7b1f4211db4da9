"""A corrupt checkpoint: the trial goes on from the newest earlier one that loads, or one error."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from auv_ray.experiments.checkpoint_fallback import (
    CheckpointLoadError,
    EarlierCheckpointOnFailure,
    earlier_checkpoints,
    recorded_total_time_s,
)


class LoadsUnlessCorrupt:
    """Stands in for RLlib's Algorithm.load_checkpoint: fails on a folder holding ``corrupt``."""

    def __init__(self):
        self.loaded: list[str] = []
        self._time_total = 999.0  # what Tune set from the checkpoint it asked for

    def load_checkpoint(self, checkpoint_dir) -> None:
        if (Path(checkpoint_dir) / "corrupt").exists():
            raise EOFError("Ran out of input\nmore detail")
        self.loaded.append(Path(checkpoint_dir).name)


class Trial(EarlierCheckpointOnFailure, LoadsUnlessCorrupt):
    pass


def _trial(tmp_path: Path, corrupt: set[int], count: int = 3) -> Path:
    trial = tmp_path / "PPO_seed=0"
    rows = []
    for i in range(count):
        folder = trial / f"checkpoint_{i:06d}"
        folder.mkdir(parents=True)
        if i in corrupt:
            (folder / "corrupt").touch()
        rows.append({"training_iteration": 2 * (i + 1), "time_total_s": 10.0 * (i + 1)})
        rows[-1]["checkpoint_dir_name"] = folder.name
    (trial / "result.json").write_text("\n".join(json.dumps(r) for r in rows) + "\n")
    return trial


def test_a_loadable_checkpoint_is_loaded_as_asked(tmp_path):
    trial = _trial(tmp_path, corrupt=set())
    algo = Trial()
    algo.load_checkpoint(str(trial / "checkpoint_000002"))
    assert algo.loaded == ["checkpoint_000002"] and algo._time_total == 999.0


def test_a_corrupt_checkpoint_falls_back_to_the_newest_earlier_one_that_loads(tmp_path, caplog):
    trial = _trial(tmp_path, corrupt={2, 1})
    algo = Trial()
    algo.load_checkpoint(str(trial / "checkpoint_000002"))
    assert algo.loaded == ["checkpoint_000000"]
    assert algo._time_total == 10.0  # the time recorded with checkpoint_000000
    assert "checkpoint_000002 cannot be loaded (EOFError: Ran out of input)" in caplog.text
    assert "goes on from the earlier checkpoint_000000" in caplog.text


def test_no_checkpoint_loads_gives_one_error_naming_it(tmp_path):
    trial = _trial(tmp_path, corrupt={0, 1, 2})
    with pytest.raises(CheckpointLoadError) as error:
        Trial().load_checkpoint(str(trial / "checkpoint_000002"))
    message = str(error.value)
    assert "checkpoint_000002 cannot be loaded (EOFError: Ran out of input)" in message
    assert "no earlier checkpoint_*" in message and str(trial) in message
    assert "\n" not in message


def test_earlier_checkpoints_and_recorded_time(tmp_path):
    trial = _trial(tmp_path, corrupt=set())
    assert [p.name for p in earlier_checkpoints(trial / "checkpoint_000002")] == [
        "checkpoint_000001",
        "checkpoint_000000",
    ]
    assert earlier_checkpoints(tmp_path / "elsewhere") == []  # not a trial's checkpoint folder
    assert recorded_total_time_s(trial / "checkpoint_000001") == 20.0
    assert math.isnan(recorded_total_time_s(tmp_path / "x" / "checkpoint_000000"))
