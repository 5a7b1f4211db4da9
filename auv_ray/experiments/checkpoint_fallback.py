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
"""

from __future__ import annotations

import json
import logging
import math
from pathlib import Path

logger = logging.getLogger(__name__)


class CheckpointLoadError(RuntimeError):
    """No checkpoint of the trial could be loaded."""


def earlier_checkpoints(checkpoint_dir: Path) -> list[Path]:
    """The trial's ``checkpoint_*`` folders older than ``checkpoint_dir``, newest first."""
    if not checkpoint_dir.name.startswith("checkpoint_"):
        return []
    siblings = (
        p
        for p in checkpoint_dir.parent.glob("checkpoint_*")
        if p.is_dir() and p.name < checkpoint_dir.name
    )
    return sorted(siblings, reverse=True)


def results_by_checkpoint(trial_dir: Path) -> dict[str, dict]:
    """Checkpoint folder name -> the result it was saved with, read from ``result.json``."""
    result_file = Path(trial_dir) / "result.json"
    if not result_file.is_file():
        return {}
    results = {}
    for line in result_file.read_text().splitlines():
        try:
            row = json.loads(line)
        except json.JSONDecodeError:
            continue
        if isinstance(row, dict) and row.get("checkpoint_dir_name"):
            results[row["checkpoint_dir_name"]] = row
    return results


def recorded_total_time_s(checkpoint_dir: Path) -> float:
    """``time_total_s`` of the result the checkpoint was saved with (``result.json``), or NaN."""
    row = results_by_checkpoint(checkpoint_dir.parent).get(checkpoint_dir.name, {})
    return float(row.get("time_total_s", math.nan))


def _describe(error: BaseException) -> str:
    text = str(error).strip().splitlines()
    return f"{type(error).__name__}: {text[0] if text else ''}".rstrip(": ")


class EarlierCheckpointOnFailure:
    """Mixin for a Tune-run RLlib ``Algorithm``: fall back to an earlier checkpoint on load."""

    def load_checkpoint(self, checkpoint_dir) -> None:
        wanted = Path(checkpoint_dir)
        try:
            super().load_checkpoint(checkpoint_dir)
            return
        except Exception as error:  # noqa: BLE001 - any failure to load is a corrupt checkpoint
            first_error = error
        for candidate in earlier_checkpoints(wanted):
            try:
                super().load_checkpoint(str(candidate))
            except Exception as error:  # noqa: BLE001
                logger.warning(
                    "checkpoint %s cannot be loaded either (%s)", candidate, _describe(error)
                )
                continue
            logger.warning(
                "checkpoint %s cannot be loaded (%s); the trial goes on from the earlier %s",
                wanted,
                _describe(first_error),
                candidate.name,
            )
            time_total_s = recorded_total_time_s(candidate)
            if math.isfinite(time_total_s):
                self._time_total = time_total_s  # Tune set it from the checkpoint that failed
            return
        raise CheckpointLoadError(
            f"checkpoint {wanted} cannot be loaded ({_describe(first_error)}) and no earlier "
            f"checkpoint_* of this trial loads; its results so far are kept in {wanted.parent}"
        ) from first_error
