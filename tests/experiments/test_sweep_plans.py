"""Sweeps that extend each other and blocks: what the shipped files resolve to is recorded, and
``extends`` merges, removes and inherits as documented."""

from __future__ import annotations

import importlib.util
import json
import sys
import textwrap
from pathlib import Path

import pytest

from auv_ray.experiments.recorded_plan import changed_keys, plan_record
from auv_ray.experiments.sweeps import SweepConfigError, budgets_of, merge_over, resolve_sweep

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def recorder():
    path = ROOT / "scripts" / "record_sweep_plans.py"
    spec = importlib.util.spec_from_file_location("record_sweep_plans", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def test_shipped_sweeps_resolve_to_the_recorded_plans(recorder):
    recorded = json.loads(recorder.RECORD.read_text())
    current = recorder.shipped_plans()
    assert sorted(current) == sorted(recorded), "sweeps or budgets added or removed"
    changes = {key: changed_keys(recorded[key], current[key]) for key in current}
    changes = {key: change for key, change in changes.items() if change}
    assert not changes, f"{changes}: rerun scripts/record_sweep_plans.py if intended"


def test_the_grids_are_the_main_job_with_one_key_searched():
    for grid, key in (("dreamer_kl", "kl_scale"), ("dreamer_lr", "world_model_lr")):
        for budget in ("quick", "full", "thesis"):
            (exp,) = resolve_sweep(grid, budget).experiments
            (main,) = resolve_sweep("seeds", budget, algorithms=["dreamerv2"]).experiments
            assert key in exp.search_space and key not in exp.training
            assert exp.training == {k: v for k, v in main.training.items() if k != key}
            assert exp.env_config == main.env_config and exp.stop == main.stop
    (ppo_grid,) = resolve_sweep("ppo_lr", "full").experiments
    (ppo,) = resolve_sweep("seeds", "full", algorithms=["ppo"]).experiments
    assert ppo_grid.training == {k: v for k, v in ppo.training.items() if k != "lr"}
    assert budgets_of("ppo_lr") == ("quick", "full")  # its file removes the thesis budget


def test_the_cpu_settings_are_one_block_for_both_tasks():
    (main,) = resolve_sweep("seeds", "quick", algorithms=["dreamerv2"]).experiments
    (path,) = resolve_sweep("path_following", "full", algorithms=["dreamerv2"]).experiments
    for key in ("model_size", "batch_length_L", "actor_entropy", "prefill_steps", "train_every"):
        assert main.training[key] == path.training[key], key
    assert (
        main.training_episode_limits == path.training_episode_limits == {"max_episode_steps": 300}
    )


def test_merge_over_removes_keys_set_to_null():
    base = {"a": {"b": 1, "c": 2}, "d": 3, "e": [1]}
    merged = merge_over(base, {"a": {"b": None, "x": {"y": None, "z": 1}}, "d": None, "e": [2]})
    assert merged == {"a": {"c": 2, "x": {"z": 1}}, "e": [2]}
    assert base == {"a": {"b": 1, "c": 2}, "d": 3, "e": [1]}


PARENT = """
description: parent
env: auv_ray/PathFollowing-v0
seeds: 2
algorithms:
  ppo:
    env_config: {observation: {vector: true, image: false}}
    training: {lr: 1.0e-3, gamma: 0.99}
  dreamerv2:
    env_config: {observation: {image: false}}
budgets:
  quick: {stop: {training_iteration: 1}, algorithms: {ppo: {training: {num_epochs: 2}}}}
  full: {stop: {training_iteration: 5}}
"""


def _write(folder: Path, name: str, body: str) -> str:
    path = folder / f"{name}.yaml"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(textwrap.dedent(body))
    return str(path)


def test_a_child_sweep_starts_from_its_parents_budget(tmp_path):
    _write(tmp_path, "parent", PARENT)
    child = _write(
        tmp_path,
        "child",
        """
        extends: parent.yaml
        seeds: 1
        algorithms:
          dreamerv2: null
          ppo:
            training: {gamma: null}
            search_space: {gamma: [0.9, 0.99]}
        budgets:
          full: null
          thesis: {stop: {training_iteration: 9}}
        """,
    )
    assert budgets_of(child) == ("quick", "thesis")
    (quick,) = resolve_sweep(child, "quick").experiments
    assert quick.algorithm == "ppo" and quick.seeds == (0,)
    assert quick.training == {"lr": 1.0e-3, "num_epochs": 2}  # the parent's quick budget
    assert [t["gamma"] for t in quick.trials()] == [0.9, 0.99]
    (thesis,) = resolve_sweep(child, "thesis").experiments  # the parent's top level
    assert thesis.training == {"lr": 1.0e-3} and thesis.stop == {"training_iteration": 9}
    with pytest.raises(SweepConfigError, match="has no budget 'full'"):
        resolve_sweep(child, "full")


def test_a_block_is_merged_under_the_mapping_that_names_it(tmp_path):
    _write(
        tmp_path,
        "blocks/base_ppo",
        "training: {lr: 1.0e-3, gamma: 0.9}\nmodel: {fcnet_hiddens: [8]}\n",
    )
    _write(tmp_path, "blocks/ppo", "extends: blocks/base_ppo\ntraining: {gamma: 0.95}\n")
    sweep = _write(
        tmp_path,
        "uses_block",
        """
        env: auv_ray/PathFollowing-v0
        algorithms:
          ppo:
            extends: blocks/ppo
            env_config: {observation: {vector: true, image: false}}
            model: null
        budgets:
          quick: {stop: {training_iteration: 1}}
        """,
    )
    (exp,) = resolve_sweep("uses_block", "quick", sweep_dir=tmp_path).experiments
    assert exp.training == {"lr": 1.0e-3, "gamma": 0.95} and exp.model == {}
    assert resolve_sweep(sweep, "quick", sweep_dir=tmp_path).experiments[0].training == exp.training


@pytest.mark.parametrize(
    ("files", "message"),
    [
        ({"a": "extends: b.yaml\n", "b": "extends: a.yaml\n"}, "sweeps extend each other"),
        ({"a": "extends: nowhere\n"}, "no sweep or block 'nowhere'"),
        ({"a": "extends: [b.yaml, c.yaml]\n"}, "names one sweep at the top level"),
        ({"a": "extends: 3\n"}, "must name a sweep or block"),
        (
            {
                "a": PARENT.replace("  ppo:\n", "  ppo:\n    extends: blocks/x\n"),
                "blocks/x": "extends: blocks/x\n",
            },
            "blocks extend each other",
        ),
    ],
)
def test_bad_extends_is_one_line_naming_it(tmp_path, files, message):
    for name, body in files.items():
        _write(tmp_path, name, body)
    with pytest.raises(SweepConfigError) as info:
        resolve_sweep(str(tmp_path / "a.yaml"), "quick", sweep_dir=tmp_path)
    assert message in str(info.value) and "\n" not in str(info.value)


def test_dry_run_prints_the_resolved_plan_of_a_child(tmp_path, capsys):
    from auv_ray.tune import main

    _write(tmp_path, "parent", PARENT)
    child = _write(tmp_path, "child", "extends: parent.yaml\nalgorithms: {dreamerv2: null}\n")
    main(["--sweep", child, "--dry-run", "--storage-path", str(tmp_path / "r")])
    out = capsys.readouterr().out
    assert "num_epochs" in out and "dreamerv2" not in out
    assert plan_record(resolve_sweep(child).experiments[0])["training"]["num_epochs"] == 2
