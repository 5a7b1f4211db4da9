"""Where a sweep name is found: ./tune_configs first, then the copy installed with the package."""

from __future__ import annotations

import pytest

from auv_ray.experiments.sweeps import (
    SWEEP_DIR,
    SweepConfigError,
    available_sweeps,
    find_sweep_file,
    resolve_sweep,
)

LOCAL = """
description: a local copy that shadows the installed one
env: CartPole-v1
seeds: 1
stop: {training_iteration: 1}
algorithms:
  ppo: {}
budgets:
  quick: {seeds: 3}
"""


def test_outside_a_checkout_the_installed_sweeps_are_found(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # no ./tune_configs here
    assert find_sweep_file("seeds") == SWEEP_DIR / "seeds.yaml"
    assert "seeds" in available_sweeps()
    assert resolve_sweep("seeds").name == "seeds"


def test_a_file_in_the_working_directory_shadows_the_installed_one(tmp_path, monkeypatch):
    (tmp_path / "tune_configs").mkdir()
    (tmp_path / "tune_configs" / "seeds.yaml").write_text(LOCAL)
    (tmp_path / "tune_configs" / "mine.yaml").write_text(LOCAL)
    monkeypatch.chdir(tmp_path)
    assert find_sweep_file("seeds") == (tmp_path / "tune_configs" / "seeds.yaml").resolve()
    plan = resolve_sweep("seeds")
    assert plan.experiments[0].env == "CartPole-v1" and len(plan.experiments[0].seeds) == 3
    assert {"mine", "seeds", "smoke"} <= set(available_sweeps())  # local and installed names


def test_a_path_to_a_yaml_file_is_read_from_anywhere(tmp_path, monkeypatch):
    elsewhere = tmp_path / "deep" / "folder"
    elsewhere.mkdir(parents=True)
    (elsewhere / "custom.yaml").write_text(LOCAL)
    monkeypatch.chdir(tmp_path)
    plan = resolve_sweep(str(elsewhere / "custom.yaml"))
    assert plan.name == "custom" and plan.experiments[0].env == "CartPole-v1"
    with pytest.raises(SweepConfigError, match="unknown sweep 'missing.yaml'"):
        find_sweep_file("missing.yaml")
