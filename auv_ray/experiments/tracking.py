"""Experiment tracking: TensorBoard, CSV and JSON always (``progress.csv``, ``result.json`` and
``events.out.tfevents.*`` in every trial folder, next to ``params.json``, the trial's resolved
config; the CSV and JSON files keep one row per iteration across restores, and TensorBoard shows
one point per step, ``auv_ray.experiments.result_logs``); Weights & Biases on request.

W&B modes: ``disabled`` (default), ``online`` (needs ``WANDB_API_KEY`` or ``wandb login``), and
``offline``, which needs neither network nor key. Tune's W&B logging actor runs in the trial
folder, so each trial's run lands in ``<trial>/wandb/offline-run-*`` (or under ``$WANDB_DIR``
when set), ready for a later ``wandb sync``.
"""

from __future__ import annotations

import os
from typing import Any

WANDB_MODES = ("disabled", "offline", "online")
# Seconds Tune waits for W&B uploads at shutdown (its default, 1800 s, makes Ctrl-C hang).
WANDB_UPLOAD_TIMEOUT_S = 30


def prepare_wandb_environment(mode: str) -> None:
    """Set the W&B mode before Ray starts, so the logging actors inherit it."""
    if mode not in WANDB_MODES:
        raise ValueError(f"--wandb must be one of {', '.join(WANDB_MODES)}, got '{mode}'")
    os.environ["WANDB_MODE"] = mode
    if mode != "disabled":
        os.environ.setdefault("WANDB_SILENT", "true")


def tune_callbacks(mode: str, *, project: str, group: str) -> list[Any]:
    """Tune logger callbacks: the restore-safe CSV, JSON and TensorBoard loggers (Tune adds none
    of its own then), and a W&B logger unless ``mode`` is disabled."""
    if mode not in WANDB_MODES:
        raise ValueError(f"--wandb must be one of {', '.join(WANDB_MODES)}, got '{mode}'")
    from auv_ray.experiments.result_logs import result_loggers

    if mode == "disabled":
        return result_loggers()
    from ray.air.integrations.wandb import WandbLoggerCallback

    return [
        *result_loggers(),
        WandbLoggerCallback(
            project=project,
            group=group,
            mode=mode,
            upload_timeout=WANDB_UPLOAD_TIMEOUT_S,
            log_config=False,
            save_checkpoints=False,
        ),
    ]
