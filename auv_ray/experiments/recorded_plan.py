"""The resolved plan of an experiment, recorded in its results folder, and the check that a
``--resume`` continues that plan and not an edited one.

A run writes ``<storage>/<algorithm>/sweep_plan.json`` (budget applied, overrides in) before its
first trial starts. Tune's restore goes on with the configs it saved, whatever the sweep file
says now, so :func:`check_resume` compares the plan resolved today with the recorded one and
refuses, in one line naming every changed key (old → new), to resume a plan that changed.
"""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path
from typing import Any

from auv_ray.experiments.sweeps import ExperimentPlan, SweepConfigError, SweepPlan

PLAN_FILE = "sweep_plan.json"
# Derived from the seeds and the search space (compared there, key by key).
_DERIVED_KEYS = ("trials",)


def experiment_path(plan: SweepPlan, exp: ExperimentPlan) -> str:
    """Where one algorithm's Tune experiment writes: ``<storage>/<algorithm>``."""
    return f"{plan.storage_path.rstrip('/')}/{exp.algorithm}"


def plan_record(exp: ExperimentPlan) -> dict[str, Any]:
    """The experiment as plain JSON values (what :func:`save_plan` writes)."""
    record = {**asdict(exp), "trials": exp.trials(), "seeds": list(exp.seeds)}
    return json.loads(json.dumps(record, sort_keys=True, default=str))


def save_plan(plan: SweepPlan, exp: ExperimentPlan) -> None:
    """Write the resolved experiment next to its trials (local storage only)."""
    if "://" in plan.storage_path:
        return
    folder = Path(experiment_path(plan, exp))
    folder.mkdir(parents=True, exist_ok=True)
    (folder / PLAN_FILE).write_text(json.dumps(plan_record(exp), indent=2, sort_keys=True))


def changed_keys(recorded: Any, current: Any, prefix: str = "") -> list[tuple[str, Any, Any]]:
    """``(dotted key, recorded value, current value)`` for every leaf that differs; a key
    present on one side only has ``None`` on the other."""
    if isinstance(recorded, dict) and isinstance(current, dict):
        changes = []
        for key in sorted(set(recorded) | set(current), key=str):
            if prefix == "" and key in _DERIVED_KEYS:
                continue
            changes += changed_keys(
                recorded.get(key), current.get(key), f"{prefix}.{key}" if prefix else str(key)
            )
        return changes
    return [] if recorded == current else [(prefix, recorded, current)]


def check_resume(plan: SweepPlan) -> None:
    """Raise :class:`SweepConfigError` when an experiment's recorded plan differs from ``plan``'s.

    Experiments without a recorded plan (not started yet, or on a URI) are not compared."""
    for exp in plan.experiments:
        if "://" in plan.storage_path:
            continue
        path = Path(experiment_path(plan, exp)) / PLAN_FILE
        if not path.is_file():
            continue
        try:
            recorded = json.loads(path.read_text())
        except (OSError, json.JSONDecodeError) as error:
            raise SweepConfigError(f"cannot read the recorded plan {path}: {error}") from None
        changes = changed_keys(recorded, plan_record(exp))
        if changes:
            listed = "; ".join(f"{key}: {old!r} → {new!r}" for key, old, new in changes)
            raise SweepConfigError(
                f"--resume: the {exp.algorithm} plan differs from the one recorded in {path} "
                f"({listed}); revert the sweep file (or the command-line overrides) to resume, "
                "or start a new results folder with --storage-path"
            )
