"""The files the sweep's final evaluation writes for a trial, made up for the tests."""

from __future__ import annotations

import csv
import json
from pathlib import Path

from auv_ray.evaluation.report import CSV_COLUMNS


def write_evaluation(trial: Path, successes, collisions, returns, seed: int = 1_000_000) -> Path:
    """``<experiment>/evaluation/<trial>/episodes.csv`` and ``metrics.json`` for ``trial``."""
    folder = trial.parent / "evaluation" / trial.name
    folder.mkdir(parents=True)
    with (folder / "episodes.csv").open("w", newline="") as handle:
        writer = csv.DictWriter(handle, CSV_COLUMNS)
        writer.writeheader()
        for i, (s, c, r) in enumerate(zip(successes, collisions, returns, strict=True)):
            writer.writerow(
                {
                    "index": i,
                    "seed": seed + i,
                    "success": int(s),
                    "collision": int(c),
                    "progress": 1.0,
                    "mean_cross_track_error_m": 0.5,
                    "mean_cross_track_error_near_corners_m": 0.8,
                    "length": 300,
                    "episode_return": r,
                    "terminated": 1,
                    "truncated": 0,
                }
            )
    (folder / "metrics.json").write_text(json.dumps({"seed": seed, "episodes": len(successes)}))
    return folder
