"""Check that a sweep's local storage path can hold results before Ray starts.

Tune creates the results folder itself, hours after start-up for a late experiment, and a
path that cannot be written then ends in a traceback. :func:`check_storage` creates the folder,
writes, flushes and deletes a small probe file, and turns any failure into one line naming the
path and the cause. Folders it created for the probe are removed again when the probe fails, so
a refused path leaves nothing behind. URIs (``s3://…``, ``gs://…``) are not probed: their
credentials and buckets are checked by Ray's own filesystem layer when the run starts.
"""

from __future__ import annotations

import errno
import os
from pathlib import Path

from auv_ray.experiments.sweeps import SweepConfigError

PROBE_BYTES = 64 * 1024  # enough to hit a full disk's last block, small enough to be instant
PROBE_NAME = ".auv_ray_storage_probe"

_CAUSES: dict[int | None, str] = {
    errno.ENOSPC: "the disk is full",
    errno.EDQUOT: "the disk quota is exceeded",
    errno.EROFS: "the filesystem is read-only",
    errno.EACCES: "permission denied",
    errno.EPERM: "permission denied",
    errno.ENOTDIR: "it or a folder above it is a file, not a directory",
    errno.EEXIST: "it exists and is not a directory",
    errno.ENOENT: "a part of it cannot be created",
}


class StorageError(SweepConfigError):
    """A storage path that cannot hold results; the message is one line."""


def _cause(error: OSError) -> str:
    return _CAUSES.get(error.errno, error.strerror or type(error).__name__)


def _missing_parents(folder: Path) -> list[Path]:
    """The folders from ``folder`` upwards that do not exist yet, deepest first."""
    missing = []
    for candidate in (folder, *folder.parents):
        if candidate.exists() or candidate.is_symlink():
            break
        missing.append(candidate)
    return missing


def _remove_created(created: list[Path]) -> None:
    for folder in created:  # deepest first
        try:
            folder.rmdir()
        except OSError:
            return


def _write_probe(folder: Path) -> None:
    probe = folder / PROBE_NAME
    try:
        with open(probe, "wb") as handle:
            handle.write(b"\0" * PROBE_BYTES)
            handle.flush()
            os.fsync(handle.fileno())
    finally:
        probe.unlink(missing_ok=True)


def check_storage(storage_path: str) -> None:
    """Raise :class:`StorageError` unless results can be written under local ``storage_path``."""
    if "://" in storage_path:
        return
    folder = Path(storage_path).expanduser()
    created = _missing_parents(folder)
    try:
        if folder.exists() and not folder.is_dir():
            raise NotADirectoryError(errno.ENOTDIR, "not a directory")
        folder.mkdir(parents=True, exist_ok=True)
        _write_probe(folder)
    except OSError as error:
        _remove_created(created)
        raise StorageError(
            f"--storage-path '{storage_path}' cannot hold results: {_cause(error)} "
            "(choose a writable local directory or an s3:// / gs:// URI)"
        ) from None
    _remove_created(created)  # Tune creates the folders itself; leave the tree as it was
