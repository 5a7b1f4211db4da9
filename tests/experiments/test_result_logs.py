"""Result logs keep one row per iteration when a restored trial redoes iterations."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from auv_ray.experiments.result_logs import (
    ResumeSafeCSVLoggerCallback,
    ResumeSafeJsonLoggerCallback,
    ResumeSafeTBXLoggerCallback,
    drop_csv_rows_from,
    drop_json_lines_from,
)


class FakeTrial:
    """What Tune's file loggers read from a trial: its folder, config, no checkpoint to sync,
    no searched parameters (the TensorBoard logger writes those as hparams at the end)."""

    checkpoint = None
    evaluated_params: dict = {}

    def __init__(self, folder: Path):
        self.local_path = str(folder)
        self.config = {"seed": 0}
        self.init_local_path()  # Tune creates the trial folder before any logger sees it

    def init_local_path(self) -> None:
        Path(self.local_path).mkdir(parents=True, exist_ok=True)


def _result(iteration: int, run: str) -> dict:
    return {"training_iteration": iteration, "run": run, "nested": {"loss": iteration / 10}}


def _log_with_a_restore(callback, trial) -> None:
    """Iterations 1-4, the trial fails, is restored from iteration 2's checkpoint, runs 3-5."""
    callback.on_trial_start(0, [], trial)
    for i in (1, 2, 3, 4):
        callback.on_trial_result(0, [], trial, _result(i, "lost"))
    callback.on_trial_error(0, [], trial)
    callback.on_trial_start(0, [], trial)
    for i in (3, 4, 5):
        callback.on_trial_result(0, [], trial, _result(i, "went on"))
    callback.on_trial_complete(0, [], trial)


def _log_with_a_late_result(callback, trial) -> None:
    """As above, but the lost run's result for iteration 5 reaches the driver after the error."""
    callback.on_trial_start(0, [], trial)
    for i in (1, 2, 3, 4):
        callback.on_trial_result(0, [], trial, _result(i, "lost"))
    callback.on_trial_error(0, [], trial)
    callback.on_trial_result(0, [], trial, _result(5, "lost"))
    callback.on_trial_start(0, [], trial)
    for i in (3, 4, 5, 6):
        callback.on_trial_result(0, [], trial, _result(i, "went on"))
    callback.on_trial_complete(0, [], trial)


def test_a_late_result_of_the_lost_run_leaves_no_duplicate(tmp_path):
    trials = {name: FakeTrial(tmp_path / name) for name in ("csv", "json", "tbx")}
    _log_with_a_late_result(ResumeSafeCSVLoggerCallback(), trials["csv"])
    _log_with_a_late_result(ResumeSafeJsonLoggerCallback(), trials["json"])
    _log_with_a_late_result(ResumeSafeTBXLoggerCallback(), trials["tbx"])
    with (tmp_path / "csv" / "progress.csv").open(newline="") as f:
        rows = list(csv.DictReader(f))
    assert [int(r["training_iteration"]) for r in rows] == [1, 2, 3, 4, 5, 6]
    assert [r["run"] for r in rows] == ["lost"] * 2 + ["went on"] * 4
    results = [json.loads(x) for x in (tmp_path / "json" / "result.json").read_text().splitlines()]
    assert [(r["training_iteration"], r["run"]) for r in results] == [
        (1, "lost"),
        (2, "lost"),
        *[(i, "went on") for i in (3, 4, 5, 6)],
    ]
    steps = [step for step, _ in _tensorboard_points(tmp_path / "tbx", LOSS_TAG)]
    assert steps == [1, 2, 3, 4, 5, 6]


def test_progress_csv_keeps_the_run_that_went_on(tmp_path):
    trial = FakeTrial(tmp_path / "trial")
    _log_with_a_restore(ResumeSafeCSVLoggerCallback(), trial)
    with (tmp_path / "trial" / "progress.csv").open(newline="") as f:
        rows = list(csv.DictReader(f))
    assert [int(r["training_iteration"]) for r in rows] == [1, 2, 3, 4, 5]
    assert [r["run"] for r in rows] == ["lost", "lost", "went on", "went on", "went on"]
    assert rows[-1]["nested/loss"] == "0.5"


def test_result_json_keeps_the_run_that_went_on(tmp_path):
    trial = FakeTrial(tmp_path / "trial")
    _log_with_a_restore(ResumeSafeJsonLoggerCallback(), trial)
    lines = (tmp_path / "trial" / "result.json").read_text().splitlines()
    results = [json.loads(line) for line in lines]
    assert [r["training_iteration"] for r in results] == [1, 2, 3, 4, 5]
    assert [r["run"] for r in results][1:3] == ["lost", "went on"]


def test_a_new_driver_trims_what_the_killed_one_wrote(tmp_path):
    """``--resume`` after the driver died: fresh callbacks meet the old files."""
    trial = FakeTrial(tmp_path / "trial")
    for callback in (ResumeSafeCSVLoggerCallback(), ResumeSafeJsonLoggerCallback()):
        for i in (1, 2, 3):
            callback.on_trial_result(0, [], trial, _result(i, "killed"))
    for callback in (ResumeSafeCSVLoggerCallback(), ResumeSafeJsonLoggerCallback()):
        callback.on_trial_result(0, [], trial, _result(3, "resumed"))
    with (tmp_path / "trial" / "progress.csv").open(newline="") as f:
        assert [r["run"] for r in csv.DictReader(f)] == ["killed", "killed", "resumed"]
    results = [json.loads(x) for x in (tmp_path / "trial" / "result.json").read_text().splitlines()]
    assert [r["run"] for r in results] == ["killed", "killed", "resumed"]


@pytest.mark.parametrize("first_redone, dropped", [(1, 3), (3, 1), (4, 0)])
def test_drop_from_an_iteration(tmp_path, first_redone, dropped):
    path = tmp_path / "progress.csv"
    path.write_text("a,training_iteration\nx,1\ny,2\nz,3\n")
    assert drop_csv_rows_from(path, first_redone) == dropped
    assert path.read_text().splitlines()[0] == "a,training_iteration"
    assert len(path.read_text().splitlines()) == 4 - dropped


def test_a_json_line_cut_by_a_crash_is_dropped(tmp_path):
    path = tmp_path / "result.json"
    path.write_text('{"training_iteration": 1}\n{"training_iteration": 2}\n{"training_it')
    assert drop_json_lines_from(path, 2) == 2
    assert path.read_text() == '{"training_iteration": 1}\n'


def test_files_without_iterations_are_left_alone(tmp_path):
    csv_path, json_path = tmp_path / "progress.csv", tmp_path / "result.json"
    csv_path.write_text("a,b\n1,2\n")
    json_path.write_text('{"a": 1}\n')
    assert drop_csv_rows_from(csv_path, 1) == 0 and drop_json_lines_from(json_path, 1) == 0
    assert drop_csv_rows_from(tmp_path / "missing.csv", 1) == 0
    assert csv_path.read_text() == "a,b\n1,2\n" and json_path.read_text() == '{"a": 1}\n'


def test_a_restored_trial_with_one_key_more_widens_the_header(tmp_path):
    """Tune's logger wrote such rows under the old header, shifting every column after it."""
    trial = FakeTrial(tmp_path / "trial")
    callback = ResumeSafeCSVLoggerCallback()
    callback.on_trial_result(0, [], trial, {"training_iteration": 1, "success_rate": 0.5})
    callback.on_trial_error(0, [], trial)
    restored = {"training_iteration": 2, "restored_key": 7, "success_rate": 0.75}
    callback.on_trial_result(0, [], trial, restored)
    callback.on_trial_result(0, [], trial, {"training_iteration": 3, "success_rate": 1.0})
    with (tmp_path / "trial" / "progress.csv").open(newline="") as f:
        rows = list(csv.DictReader(f))
    assert [r["success_rate"] for r in rows] == ["0.5", "0.75", "1.0"]
    assert [r["restored_key"] for r in rows] == ["", "7", ""]


def _tensorboard_points(folder: Path, tag: str) -> list[tuple[int, float]]:
    """(step, value) of ``tag`` as TensorBoard shows them: every event file of the folder, in
    order, with its purge markers applied."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    events = EventAccumulator(str(folder))
    events.Reload()
    return [(e.step, round(e.value, 6)) for e in events.Scalars(tag)]


LOSS_TAG = "ray/tune/nested/loss"


def test_tensorboard_shows_each_step_once_after_a_restore(tmp_path):
    trial = FakeTrial(tmp_path / "trial")
    _log_with_a_restore(ResumeSafeTBXLoggerCallback(), trial)
    assert len(list((tmp_path / "trial").glob("events.out.tfevents.*"))) == 2
    assert _tensorboard_points(tmp_path / "trial", LOSS_TAG) == [
        (step, step / 10) for step in (1, 2, 3, 4, 5)
    ]


def _kill_then_resume_at_2(killed_trial, resumed_trial) -> None:
    """A driver logs iterations 1-3 of ``killed_trial`` and dies (its points reached the disk);
    a new driver's callbacks log ``resumed_trial`` from iteration 2, with loss 2.0."""
    killed = ResumeSafeTBXLoggerCallback()
    for i in (1, 2, 3):
        killed.on_trial_result(0, [], killed_trial, _result(i, "killed"))
    killed._trial_writer[killed_trial].close()  # its points reached the disk (close waits)
    resumed = ResumeSafeTBXLoggerCallback()
    resumed.on_trial_result(0, [], resumed_trial, _result(2, "resumed") | {"nested": {"loss": 2.0}})
    resumed.on_trial_complete(0, [], resumed_trial)


def test_tensorboard_after_a_new_driver_and_for_a_trial_without_results(tmp_path):
    trial = FakeTrial(tmp_path / "trial")
    _kill_then_resume_at_2(trial, trial)
    assert _tensorboard_points(tmp_path / "trial", LOSS_TAG) == [(1, 0.1), (2, 2.0)]
    empty = FakeTrial(tmp_path / "empty")
    callback = ResumeSafeTBXLoggerCallback()
    callback.on_trial_start(0, [], empty)
    callback.on_trial_complete(0, [], empty)  # ended before a result: no writer, no file
    assert not list((tmp_path / "empty").glob("events.out.tfevents.*"))


class FakeStorage:
    """Where Tune syncs a trial's folder to (``trial.storage``): a local pyarrow filesystem."""

    def __init__(self, folder: Path):
        import pyarrow.fs

        self.storage_filesystem = pyarrow.fs.LocalFileSystem()
        self.trial_fs_path = str(folder)


def test_tensorboard_after_resume_into_a_new_staging_folder(tmp_path):
    """``--resume`` in a new driver: Tune stages the trial in a new, empty local folder and syncs
    it to the storage folder, where the killed driver's event file already is."""
    storage = tmp_path / "storage" / "trial"
    staged = FakeTrial(tmp_path / "staging" / "trial")
    staged.storage = FakeStorage(storage)
    _kill_then_resume_at_2(FakeTrial(storage), staged)
    for path in (tmp_path / "staging" / "trial").glob("events.out.tfevents.*"):
        path.rename(storage / path.name)  # the sync
    assert _tensorboard_points(storage, LOSS_TAG) == [(1, 0.1), (2, 2.0)]
