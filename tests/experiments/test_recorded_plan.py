"""``--resume`` continues the recorded plan or refuses, in one line naming what changed."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from auv_ray.experiments.recorded_plan import (
    PLAN_FILE,
    changed_keys,
    check_resume,
    plan_record,
    save_plan,
)
from auv_ray.experiments.sweeps import SweepConfigError, resolve_sweep
from auv_ray.tune import main

REPO = Path(__file__).resolve().parents[2]
SMOKE = (REPO / "tune_configs" / "smoke.yaml").read_text()


def _sweep_file(folder: Path, text: str) -> Path:
    path = folder / "mine.yaml"
    path.write_text(text)
    return path


def test_changed_keys_lists_each_differing_leaf_with_both_values():
    recorded = {"training": {"lr": 3e-4, "gamma": 0.99}, "seeds": [0, 1], "trials": [1]}
    current = {"training": {"lr": 9e-4, "gamma": 0.99, "clip_param": 0.2}, "seeds": [0, 1, 2]}
    assert changed_keys(recorded, current) == [
        ("seeds", [0, 1], [0, 1, 2]),
        ("training.clip_param", None, 0.2),
        ("training.lr", 3e-4, 9e-4),
    ]
    assert changed_keys(recorded, recorded) == []


def test_the_recorded_plan_reads_back_equal_to_the_resolved_one(tmp_path):
    plan = resolve_sweep("smoke", "quick", storage_path=tmp_path)
    for exp in plan.experiments:
        save_plan(plan, exp)
        recorded = json.loads((tmp_path / exp.algorithm / PLAN_FILE).read_text())
        assert recorded == plan_record(exp) and recorded["training"] == exp.training
    check_resume(plan)  # the same plan resumes


def test_resume_of_an_edited_sweep_stops_in_one_line_and_says_how_to_go_on(tmp_path, capsys):
    storage = tmp_path / "results"
    sweep = _sweep_file(tmp_path, SMOKE)
    plan = resolve_sweep(str(sweep), "quick", storage_path=storage)
    for exp in plan.experiments:
        save_plan(plan, exp)  # what the interrupted run recorded
    before = sorted(p.relative_to(storage) for p in storage.rglob("*"))
    _sweep_file(tmp_path, SMOKE.replace("lr: 3.0e-4", "lr: 9.0e-4"))

    code = main(["--sweep", str(sweep), "--storage-path", str(storage), "--resume"])

    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert code == 2 and len(err) == 1, err
    assert err[0].startswith("error: --resume: the ppo plan differs from the one recorded in ")
    assert "training.lr: 0.0003 → 0.0009" in err[0]
    assert "revert the sweep file" in err[0] and "new results folder" in err[0]
    assert sorted(p.relative_to(storage) for p in storage.rglob("*")) == before


def test_a_changed_override_is_a_change_of_plan_too(tmp_path):
    plan = resolve_sweep("smoke", "quick", storage_path=tmp_path)
    for exp in plan.experiments:
        save_plan(plan, exp)
    more_seeds = resolve_sweep("smoke", "quick", storage_path=tmp_path, num_seeds=3)
    with pytest.raises(SweepConfigError, match=re.escape("seeds: [0, 1] → [0, 1, 2]")):
        check_resume(more_seeds)
