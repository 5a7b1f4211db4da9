"""Tracking: W&B only on request, offline without network or key, bounded shutdown wait."""

from __future__ import annotations

import os

import pytest

from auv_ray.experiments.result_logs import (
    ResumeSafeCSVLoggerCallback,
    ResumeSafeJsonLoggerCallback,
    ResumeSafeTBXLoggerCallback,
)
from auv_ray.experiments.tracking import (
    WANDB_UPLOAD_TIMEOUT_S,
    prepare_wandb_environment,
    tune_callbacks,
)


def test_disabled_adds_only_the_result_loggers():
    callbacks = tune_callbacks("disabled", project="p", group="g")
    assert [type(c) for c in callbacks] == [
        ResumeSafeCSVLoggerCallback,
        ResumeSafeJsonLoggerCallback,
        ResumeSafeTBXLoggerCallback,
    ]


def test_tune_adds_no_file_logger_of_its_own_beside_ours():
    from ray.tune.logger import CSVLoggerCallback, JsonLoggerCallback, TBXLoggerCallback
    from ray.tune.utils.callback import _create_default_callbacks

    callbacks = _create_default_callbacks(tune_callbacks("disabled", project="p", group="g"))
    for kind in (CSVLoggerCallback, JsonLoggerCallback, TBXLoggerCallback):
        assert sum(isinstance(c, kind) for c in callbacks) == 1, kind.__name__


def test_offline_logger_needs_no_key_and_has_a_short_upload_timeout(tmp_path, monkeypatch):
    monkeypatch.delenv("WANDB_API_KEY", raising=False)
    for name in ("WANDB_MODE", "WANDB_DIR", "WANDB_SILENT"):  # restored after the test
        monkeypatch.setenv(name, "")
    prepare_wandb_environment("offline")
    assert os.environ["WANDB_MODE"] == "offline"
    *_, callback = tune_callbacks("offline", project="auv_ray-smoke", group="ppo")
    assert callback.project == "auv_ray-smoke"
    assert callback._upload_timeout == WANDB_UPLOAD_TIMEOUT_S <= 60
    callback.setup()  # the API-key check is skipped offline


def test_unknown_mode_is_rejected():
    with pytest.raises(ValueError, match="--wandb must be one of"):
        tune_callbacks("sometimes", project="p", group="g")
