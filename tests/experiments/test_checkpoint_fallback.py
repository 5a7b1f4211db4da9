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
    earlier_stored_checkpoints,
    recorded_total_time_s,
    storage_uri,
)


class LoadsUnlessCorrupt:
    """Stands in for RLlib's Algorithm: ``load_checkpoint`` fails on a folder holding
    ``corrupt``; ``restore`` loads a (possibly remote) checkpoint as Tune's Trainable does."""

    def __init__(self):
        self.loaded: list[str] = []
        self._time_total = 999.0  # what Tune set from the checkpoint it asked for

    def load_checkpoint(self, checkpoint_dir) -> None:
        if (Path(checkpoint_dir) / "corrupt").exists():
            raise EOFError("Ran out of input\nmore detail")
        self.loaded.append((Path(checkpoint_dir) / "name").read_text())

    def restore(self, checkpoint_result) -> None:
        with checkpoint_result.checkpoint.as_directory() as checkpoint_dir:
            self.load_checkpoint(checkpoint_dir)


class Trial(EarlierCheckpointOnFailure, LoadsUnlessCorrupt):
    pass


def _trial(tmp_path: Path, corrupt: set[int], count: int = 3) -> Path:
    trial = tmp_path / "PPO_seed=0"
    rows = []
    for i in range(count):
        folder = trial / f"checkpoint_{i:06d}"
        folder.mkdir(parents=True)
        (folder / "name").write_text(folder.name)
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


def _stored(tmp_path: Path, trial: Path, name: str):
    """A checkpoint result whose checkpoint lies on a non-local pyarrow filesystem, as on S3."""
    import pyarrow.fs
    from ray.train._internal.session import _TrainingResult
    from ray.tune import Checkpoint

    storage = pyarrow.fs.SubTreeFileSystem(str(tmp_path), pyarrow.fs.LocalFileSystem())
    path = f"{trial.relative_to(tmp_path)}/{name}"
    return _TrainingResult(checkpoint=Checkpoint(path, filesystem=storage), metrics={})


def test_on_remote_storage_the_earlier_checkpoint_is_downloaded_from_the_trial(tmp_path, caplog):
    trial = _trial(tmp_path, corrupt={2})
    algo = Trial()
    algo.restore(_stored(tmp_path, trial, "checkpoint_000002"))
    assert algo.loaded == ["checkpoint_000001"]
    assert algo._time_total == 20.0  # read from the stored result.json
    assert "PPO_seed=0/checkpoint_000002 cannot be loaded (EOFError" in caplog.text
    assert "goes on from the earlier checkpoint_000001" in caplog.text
    assert algo._stored_checkpoint is None  # forgotten once restored


def test_on_remote_storage_no_checkpoint_loads_gives_one_error(tmp_path):
    trial = _trial(tmp_path, corrupt={0, 1, 2})
    with pytest.raises(CheckpointLoadError) as error:
        Trial().restore(_stored(tmp_path, trial, "checkpoint_000002"))
    message = str(error.value)
    assert message.startswith("checkpoint PPO_seed=0/checkpoint_000002 cannot be loaded")
    assert message.endswith("its results so far are kept in PPO_seed=0")


def test_storage_that_cannot_be_listed_gives_no_candidates(caplog):
    class Unlistable:
        def get_file_info(self, selector):
            raise PermissionError("AWS Error ACCESS_DENIED during ListObjectsV2")

    assert earlier_stored_checkpoints(Unlistable(), "bucket/trial/checkpoint_000002") == []
    assert "cannot list the checkpoints in bucket/trial (PermissionError: AWS Error" in caplog.text


def test_paths_on_object_stores_are_named_with_their_scheme():
    import pyarrow.fs

    class S3Like:
        type_name = "s3"

    assert storage_uri(S3Like(), "bucket/results/t/checkpoint_000002") == (
        "s3://bucket/results/t/checkpoint_000002"
    )
    assert storage_uri(pyarrow.fs.LocalFileSystem(), "/tmp/t/checkpoint_000002") == (
        "/tmp/t/checkpoint_000002"
    )


def test_downloads_and_other_folders_are_never_candidates(tmp_path):
    trial = _trial(tmp_path, corrupt=set())
    for name in ("checkpoint_tmp_0123abcd", "checkpoint_000000.old"):
        (trial / name).mkdir()
    assert [p.name for p in earlier_checkpoints(trial / "checkpoint_000002")] == [
        "checkpoint_000001",
        "checkpoint_000000",
    ]
    # A corrupt download (Tune's temporary folder, here beside this trial's checkpoints) with no
    # remote checkpoint being restored: nothing beside it is taken for an earlier checkpoint.
    download = trial / "checkpoint_tmp_ffff"
    download.mkdir()
    (download / "corrupt").touch()
    assert earlier_checkpoints(download) == []
    with pytest.raises(CheckpointLoadError):
        Trial().load_checkpoint(str(download))


def test_earlier_checkpoints_and_recorded_time(tmp_path):
    trial = _trial(tmp_path, corrupt=set())
    assert [p.name for p in earlier_checkpoints(trial / "checkpoint_000002")] == [
        "checkpoint_000001",
        "checkpoint_000000",
    ]
    assert earlier_checkpoints(tmp_path / "elsewhere") == []  # not a trial's checkpoint folder
    assert recorded_total_time_s(trial / "checkpoint_000001") == 20.0
    assert math.isnan(recorded_total_time_s(tmp_path / "x" / "checkpoint_000000"))
