"""Per-trial result logs that stay one row per iteration across restores.

When Tune restores a trial (a killed worker, an env that raised, ``--resume`` after the driver
died), the trial goes on from its latest checkpoint and redoes the iterations after it. Tune's
own CSV and JSON loggers append, so ``progress.csv`` and ``result.json`` then hold those
iterations twice: once from the run that was lost, once from the run that went on. The loggers
here are Tune's, except that before a reopened file receives its first result they drop the rows
of that result's iteration and every later one, so each file holds the run that went on, one row
per ``training_iteration``. Tune's CSV logger also writes the rows after a restore under the old
header even when their keys differ (a restored trial reports one key more), which shifts every
column after it; ours widens the header instead. TensorBoard event files cannot be rewritten:
the TensorBoard logger here starts a reopened trial's new event file with a purge marker at the
step of its first result, so TensorBoard hides the lost run's points from that step on and shows
each step once.
"""

from __future__ import annotations

import csv
import fnmatch
import io
import itertools
import json
import os
from pathlib import Path, PurePosixPath

import pyarrow.fs
from ray.air.constants import EXPR_PROGRESS_FILE, EXPR_RESULT_FILE
from ray.tune.logger import CSVLoggerCallback, JsonLoggerCallback, TBXLoggerCallback
from ray.tune.result import TIMESTEPS_TOTAL
from ray.tune.utils import flatten_dict

ITERATION_KEY = "training_iteration"
EVENTS_GLOB = "events.out.tfevents.*"


def _iteration(value) -> int | None:
    try:
        return int(float(value))
    except (TypeError, ValueError):
        return None


def _replace_text(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file, so a crash leaves the old file."""
    tmp = path.with_name(path.name + ".tmp")
    with tmp.open("w", newline="") as f:
        f.write(text)
    os.replace(tmp, path)


def drop_csv_rows_from(path: Path, first_redone: int) -> int:
    """Drop the rows of ``path`` whose iteration is ``first_redone`` or later; return how many."""
    if not path.exists() or path.stat().st_size == 0:
        return 0
    with path.open(newline="") as f:
        header, *body = list(csv.reader(f))
    if ITERATION_KEY not in header:
        return 0
    column = header.index(ITERATION_KEY)
    kept = [
        row
        for row in body
        if len(row) <= column or (it := _iteration(row[column])) is None or it < first_redone
    ]
    if len(kept) == len(body):
        return 0
    text = io.StringIO(newline="")
    csv.writer(text).writerows([header, *kept])
    _replace_text(path, text.getvalue())
    return len(body) - len(kept)


def drop_json_lines_from(path: Path, first_redone: int) -> int:
    """Drop the results of ``path`` (one JSON object per line) from iteration ``first_redone``."""
    if not path.exists():
        return 0
    lines = path.read_text().splitlines(keepends=True)
    kept = []
    for line in lines:
        try:
            iteration = _iteration(json.loads(line).get(ITERATION_KEY))
        except (json.JSONDecodeError, AttributeError):
            iteration = None  # a line cut by a crash mid-write is dropped with the redone ones
            if not line.endswith("\n"):
                continue
        if iteration is None or iteration < first_redone:
            kept.append(line)
    if len(kept) == len(lines):
        return 0
    _replace_text(path, "".join(kept))
    return len(lines) - len(kept)


def _csv_header(path: Path) -> list[str]:
    if not path.exists() or path.stat().st_size == 0:
        return []
    with path.open(newline="") as f:
        return next(csv.reader(f), [])


def widen_csv_header(path: Path, fields: list[str]) -> None:
    """Rewrite ``path`` with header ``fields`` (a superset of its own), old rows padded blank."""
    with path.open(newline="") as f:
        rows = list(csv.DictReader(f))
    text = io.StringIO(newline="")
    writer = csv.DictWriter(text, fields)
    writer.writeheader()
    writer.writerows(rows)
    _replace_text(path, text.getvalue())


class ResumeSafeCSVLoggerCallback(CSVLoggerCallback):
    """Tune's ``progress.csv`` logger, one row per iteration across restores, every row under
    its own header: a result with keys the header lacks (a restored trial reports one more
    than it did before) widens the header instead of shifting the row's columns, and a key a
    result lacks is left blank."""

    def log_trial_start(self, trial) -> None:
        # The (re)started trial's first result reopens the file and trims the rows it redoes,
        # also when a late result of the run that was lost reopened the file after that run
        # ended (the driver reports a killed worker's last result after the failure).
        self.log_trial_end(trial)

    def log_trial_result(self, iteration: int, trial, result: dict) -> None:
        path = Path(trial.local_path, EXPR_PROGRESS_FILE)
        if trial not in self._trial_files:
            self._setup_trial(trial)
            first = _iteration(result.get(ITERATION_KEY))
            if first is not None and path.exists():
                self._trial_files[trial].close()  # reopened below, after the trim
                drop_csv_rows_from(path, first)
        row = flatten_dict({k: v for k, v in result.items() if k != "config"}, delimiter="/")
        writer = self._trial_csv[trial]
        header = list(writer.fieldnames) if writer is not None else _csv_header(path)
        fields = header + [k for k in row if k not in header]
        if writer is None or fields != header:
            self._trial_files[trial].close()
            if header and fields != header:
                widen_csv_header(path, fields)
            self._trial_files[trial] = path.open("at", newline="")
            writer = csv.DictWriter(self._trial_files[trial], fields, restval="")
            if not header:
                writer.writeheader()
            self._trial_csv[trial] = writer
        writer.writerow(row)
        self._trial_files[trial].flush()


class ResumeSafeJsonLoggerCallback(JsonLoggerCallback):
    """Tune's ``result.json`` logger, one line per iteration across restores."""

    def __init__(self):
        super().__init__()
        self._untrimmed: set = set()  # (re)opened files that have not had a result yet

    def log_trial_start(self, trial) -> None:
        super().log_trial_start(trial)
        self._untrimmed.add(trial)

    def log_trial_result(self, iteration: int, trial, result: dict) -> None:
        if trial not in self._trial_files:
            self.log_trial_start(trial)
        if trial in self._untrimmed:
            self._untrimmed.discard(trial)
            first = _iteration(result.get(ITERATION_KEY))
            path = Path(trial.local_path, EXPR_RESULT_FILE)
            if first is not None and path.exists():
                self._trial_files[trial].close()
                drop_json_lines_from(path, first)
                self._trial_files[trial] = path.open("at")
        super().log_trial_result(iteration, trial, result)


def _has_event_files(trial) -> bool:
    """Whether the trial already wrote TensorBoard files: in its local folder (a restore within
    this driver) or in its storage folder (``--resume``: a new driver logs into a new, empty
    staging folder that Tune syncs to the same storage folder as the old one)."""
    if any(Path(trial.local_path).glob(EVENTS_GLOB)):
        return True
    storage = getattr(trial, "storage", None)
    if storage is None:
        return False
    try:
        infos = storage.storage_filesystem.get_file_info(
            pyarrow.fs.FileSelector(storage.trial_fs_path, allow_not_found=True)
        )
    except OSError:
        return False
    return any(fnmatch.fnmatch(PurePosixPath(info.path).name, EVENTS_GLOB) for info in infos)


class ResumeSafeTBXLoggerCallback(TBXLoggerCallback):
    """Tune's TensorBoard logger, one point per step across restores.

    A trial's event writer opens with its first result. When the trial already wrote event
    files (a restored trial, or ``--resume`` after the driver died), the new file starts
    with TensorBoard's purge marker (``purge_step``) at that result's step: TensorBoard then
    drops the earlier files' points from that step on, which are the iterations being redone.
    """

    _writers_opened = itertools.count(1)  # per process, across callbacks

    def __init__(self):
        super().__init__()
        self._unopened: set = set()  # started trials whose writer waits for the first result

    def log_trial_start(self, trial) -> None:
        if trial in self._trial_writer:
            self._trial_writer.pop(trial).close()
        trial.init_local_path()
        self._unopened.add(trial)
        self._trial_result[trial] = {}

    def log_trial_result(self, iteration: int, trial, result: dict) -> None:
        if trial not in self._trial_writer and trial not in self._unopened:
            self.log_trial_start(trial)
        if trial in self._unopened:
            self._unopened.discard(trial)
            earlier = _has_event_files(trial)
            step = result.get(TIMESTEPS_TOTAL) or result[ITERATION_KEY]
            # File names carry whole seconds only: a restore within the same second would
            # reopen (and truncate) the lost run's file without a suffix of its own, and the
            # counter keeps this process's files in the order TensorBoard reads them (by name).
            self._trial_writer[trial] = self._summary_writer_cls(
                trial.local_path,
                flush_secs=30,
                purge_step=step if earlier else None,
                filename_suffix=f".{os.getpid()}.{next(self._writers_opened):06d}",
            )
        super().log_trial_result(iteration, trial, result)

    def log_trial_end(self, trial, failed: bool = False) -> None:
        if trial in self._unopened:  # ended before its first result: no writer to close
            self._unopened.discard(trial)
            self._trial_result.pop(trial, None)
        super().log_trial_end(trial, failed)


def result_loggers() -> list:
    """The CSV, JSON and TensorBoard loggers every sweep uses instead of Tune's defaults."""
    return [
        ResumeSafeCSVLoggerCallback(),
        ResumeSafeJsonLoggerCallback(),
        ResumeSafeTBXLoggerCallback(),
    ]
