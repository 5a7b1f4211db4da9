"""A trial whose checkpoint cannot be loaded goes on from the newest earlier one that can.

Tune restores a trial (after a crash, or on ``--resume``) from the checkpoint it recorded last.
If that checkpoint is corrupted (a disk that filled up mid-write, a file cut by a copy, a
tampered pickle), RLlib fails somewhere deep inside unpickling, Tune retries the same checkpoint
``max_failures`` times and the trial ends in an error. :class:`EarlierCheckpointOnFailure`
instead tries the trial's earlier ``checkpoint_*`` folders, newest first, logs which checkpoint
failed and which one it went on from, and only when none loads raises one error that names the
checkpoint, the cause and where the trial's results are. The algorithm's own state carries its
iteration count, so the trial continues from the earlier iteration and the result logs replace
the rows of the iterations it redoes (``auv_ray.experiments.result_logs``).

On remote storage (``s3://``, ``gs://``, any pyarrow filesystem) Tune loads a download of the
checkpoint in a temporary ``checkpoint_tmp_*`` folder; the earlier checkpoints are then listed
and downloaded from the trial's folder on that storage. Only folders named as Tune names them
(``checkpoint_`` and digits) count, so another trial's download never does.
"""

from __future__ import annotations

import json
import logging
import math
import posixpath
import re
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

logger = logging.getLogger(__name__)

#: Tune's name of a trial's checkpoint folder (``checkpoint_000003``).
_CHECKPOINT_NAME = re.compile(r"checkpoint_\d+")


class CheckpointLoadError(RuntimeError):
    """No checkpoint of the trial could be loaded."""


def is_checkpoint_name(name: str) -> bool:
    """Whether ``name`` is a trial's checkpoint folder as Tune names it (not a download)."""
    return _CHECKPOINT_NAME.fullmatch(name) is not None


def earlier_checkpoints(checkpoint_dir: Path) -> list[Path]:
    """The trial's ``checkpoint_*`` folders older than ``checkpoint_dir``, newest first."""
    import pyarrow.fs

    local = pyarrow.fs.LocalFileSystem()
    return [Path(p) for p in earlier_stored_checkpoints(local, _local_path(checkpoint_dir))]


def earlier_stored_checkpoints(filesystem, checkpoint_path: str) -> list[str]:
    """The trial's ``checkpoint_*`` folders older than ``checkpoint_path`` on a pyarrow
    filesystem (local or remote): their paths there, newest first."""
    import pyarrow.fs

    parent, name = posixpath.split(checkpoint_path.rstrip("/"))
    if not is_checkpoint_name(name):
        return []
    try:
        infos = filesystem.get_file_info(pyarrow.fs.FileSelector(parent, allow_not_found=True))
    except OSError as error:  # e.g. no permission to list the bucket
        logger.warning(
            "cannot list the checkpoints in %s (%s)",
            storage_uri(filesystem, parent),
            _describe(error),
        )
        return []
    names = (
        info.base_name
        for info in infos
        if info.type == pyarrow.fs.FileType.Directory
        and is_checkpoint_name(info.base_name)
        and info.base_name < name
    )
    return [posixpath.join(parent, n) for n in sorted(names, reverse=True)]


def results_by_checkpoint(trial_dir: Path) -> dict[str, dict]:
    """Checkpoint folder name -> the result it was saved with, read from ``result.json``."""
    result_file = Path(trial_dir) / "result.json"
    if not result_file.is_file():
        return {}
    return _results_by_checkpoint(result_file.read_text())


def _local_path(path) -> str:
    return str(Path(path).absolute())  # pyarrow's local filesystem takes absolute paths


def _stored_total_time_s(filesystem, checkpoint_path: str) -> float:
    """``time_total_s`` of the result the checkpoint was saved with (``result.json``), or NaN."""
    parent, name = posixpath.split(checkpoint_path.rstrip("/"))
    try:
        with filesystem.open_input_stream(posixpath.join(parent, "result.json")) as stream:
            text = stream.read().decode()
    except (OSError, UnicodeDecodeError):
        return math.nan
    return float(_results_by_checkpoint(text).get(name, {}).get("time_total_s", math.nan))


def _results_by_checkpoint(text: str) -> dict[str, dict]:
    results = {}
    for line in text.splitlines():
        try:
            row = json.loads(line)
        except json.JSONDecodeError:
            continue
        if isinstance(row, dict) and row.get("checkpoint_dir_name"):
            results[row["checkpoint_dir_name"]] = row
    return results


def recorded_total_time_s(checkpoint_dir: Path) -> float:
    """:func:`_stored_total_time_s` of a local checkpoint folder."""
    import pyarrow.fs

    return _stored_total_time_s(pyarrow.fs.LocalFileSystem(), _local_path(checkpoint_dir))


#: pyarrow filesystem type names that are also URI schemes (``s3://bucket/...``).
_URI_SCHEMES = ("s3", "gcs", "hdfs", "abfs")


def storage_uri(filesystem, path: str) -> str:
    """``path`` on ``filesystem`` as the user would write it: with its scheme (``s3://…``) on
    object stores, as is on the local filesystem and on any other."""
    scheme = getattr(filesystem, "type_name", "local")
    return f"{scheme}://{path}" if scheme in _URI_SCHEMES else path


def _describe(error: BaseException) -> str:
    text = str(error).strip().splitlines()
    return f"{type(error).__name__}: {text[0] if text else ''}".rstrip(": ")


class _TrialCheckpoints:
    """The failed checkpoint and its earlier siblings in the trial's folder on a pyarrow
    filesystem (local, or the remote storage Tune downloaded the failed one from)."""

    def __init__(self, filesystem, checkpoint_path: str):
        self.filesystem = filesystem
        self.wanted = checkpoint_path.rstrip("/")
        self.trial_dir = posixpath.dirname(self.wanted)

    def candidates(self) -> list[str]:
        return earlier_stored_checkpoints(self.filesystem, self.wanted)

    @contextmanager
    def local_dir(self, candidate: str) -> Iterator[str]:
        """The candidate as a local folder: itself on a local filesystem, else a download."""
        from ray.tune import Checkpoint

        with Checkpoint(candidate, filesystem=self.filesystem).as_directory() as local_dir:
            yield local_dir

    def total_time_s(self, candidate: str) -> float:
        return _stored_total_time_s(self.filesystem, candidate)

    def uri(self, path: str) -> str:
        return storage_uri(self.filesystem, path)


class EarlierCheckpointOnFailure:
    """Mixin for a Tune-run RLlib ``Algorithm``: fall back to an earlier checkpoint on load."""

    #: ``(filesystem, path)`` of the checkpoint Tune is restoring (it loads a download of a
    #: remote one), or None.
    _stored_checkpoint: tuple | None = None

    def restore(self, checkpoint_path, *args, **kwargs):
        checkpoint = getattr(checkpoint_path, "checkpoint", checkpoint_path)
        filesystem = getattr(checkpoint, "filesystem", None)
        self._stored_checkpoint = None if filesystem is None else (filesystem, checkpoint.path)
        try:
            return super().restore(checkpoint_path, *args, **kwargs)
        finally:
            self._stored_checkpoint = None

    def load_checkpoint(self, checkpoint_dir) -> None:
        try:
            super().load_checkpoint(checkpoint_dir)
            return
        except Exception as error:  # noqa: BLE001 - any failure to load is a corrupt checkpoint
            first_error = error
        stored = self._stored_checkpoint
        if stored is not None and not is_checkpoint_name(Path(checkpoint_dir).name):
            trial = _TrialCheckpoints(*stored)  # a download; the trial's folder is on the storage
        else:
            import pyarrow.fs

            trial = _TrialCheckpoints(pyarrow.fs.LocalFileSystem(), _local_path(checkpoint_dir))
        for candidate in trial.candidates():
            try:
                with trial.local_dir(candidate) as candidate_dir:
                    super().load_checkpoint(candidate_dir)
            except Exception as error:  # noqa: BLE001
                logger.warning(
                    "checkpoint %s cannot be loaded either (%s)",
                    trial.uri(candidate),
                    _describe(error),
                )
                continue
            logger.warning(
                "checkpoint %s cannot be loaded (%s); the trial goes on from the earlier %s",
                trial.uri(trial.wanted),
                _describe(first_error),
                posixpath.basename(candidate),
            )
            time_total_s = trial.total_time_s(candidate)
            if math.isfinite(time_total_s):
                self._time_total = time_total_s  # Tune set it from the checkpoint that failed
            return
        raise CheckpointLoadError(
            f"checkpoint {trial.uri(trial.wanted)} cannot be loaded ({_describe(first_error)}) "
            f"and no earlier checkpoint_* of this trial loads; its results so far are kept in "
            f"{trial.uri(trial.trial_dir)}"
        ) from first_error
