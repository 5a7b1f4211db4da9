"""Sweep files: every file resolves at every budget, dry-run output, bad input rejected."""

from __future__ import annotations

import json
import textwrap

import pytest

from auv_ray.experiments.runner import describe, trial_config
from auv_ray.experiments.sweeps import (
    BUDGETS,
    STOP_KEYS,
    SweepConfigError,
    available_sweeps,
    budgets_of,
    deep_merge,
    resolve_sweep,
)
from auv_ray.experiments.value_checks import check_plan
from auv_ray.tune import main

REQUIRED_SWEEPS = {"seeds", "path_following", "dreamer_kl", "dreamer_lr", "ppo_lr", "smoke"}


def test_required_sweep_files_exist():
    assert REQUIRED_SWEEPS <= set(available_sweeps())


@pytest.mark.parametrize(
    "name, budget",
    [(name, budget) for name in sorted(REQUIRED_SWEEPS) for budget in budgets_of(name)],
)
def test_every_sweep_resolves_and_builds_its_configs(name, budget, tmp_path):
    plan = resolve_sweep(name, budget, storage_path=tmp_path)
    assert plan.experiments and plan.num_trials >= 1
    check_plan(plan)  # every value allowed, every trial's config valid
    for exp in plan.experiments:
        assert set(exp.stop) <= set(STOP_KEYS) and exp.stop
        assert exp.checkpoint.frequency >= 1 and exp.checkpoint.num_to_keep >= 1
        assert "num_env_runners" in exp.env_runners
        trials = exp.trials()
        assert len({json.dumps(t, sort_keys=True) for t in trials}) == len(trials)
        config = trial_config(exp, trials[0])
        assert config.env == exp.env
        assert config.seed == trials[0]["seed"]
        assert config.num_env_runners == exp.num_env_runners


def test_seeds_sweep_runs_both_algorithms_over_five_seeds():
    plan = resolve_sweep("seeds", "full")
    assert {e.algorithm for e in plan.experiments} == {"dreamerv2", "ppo"}
    for exp in plan.experiments:
        assert exp.seeds == (0, 1, 2, 3, 4)
        assert exp.env == "auv_ray/MovingObstacles-v0"
    ppo = next(e for e in plan.experiments if e.algorithm == "ppo")
    assert ppo.env_config["observation"]["vector"] is True
    dreamer = next(e for e in plan.experiments if e.algorithm == "dreamerv2")
    assert dreamer.env_config["observation"]["image"] is True


@pytest.mark.parametrize(
    "name, budget",
    [(name, budget) for name in sorted(REQUIRED_SWEEPS) for budget in budgets_of(name)],
)
def test_every_resolved_setting_reaches_the_built_config(name, budget):
    """What the file says is what the algorithm gets: each training key, each model key and
    the env config arrive unchanged in the trial's AlgorithmConfig."""
    for exp in resolve_sweep(name, budget).experiments:
        config = trial_config(exp, exp.trials()[0])
        for key, value in exp.training.items():
            assert getattr(config, key) == value, f"{name}[{budget}] {exp.algorithm} {key}"
        for key, value in exp.model.items():
            assert config.model_config[key] == value, f"{name}[{budget}] model {key}"
        assert config.env_config == exp.training_env_config


def test_quick_budget_fits_two_cores():
    plan = resolve_sweep("seeds", "quick")
    by_algorithm = {exp.algorithm: exp for exp in plan.experiments}
    # PPO trains on the clock; DreamerV2 on env steps (same seed, same result on any machine),
    # with a time limit that only guards slow machines.
    assert by_algorithm["ppo"].stop["time_total_s"] <= 600
    assert by_algorithm["dreamerv2"].stop["num_env_steps_sampled_lifetime"] <= 20_000
    total_s = 0.0
    for exp in plan.experiments:
        assert exp.num_env_runners == 0
        # two trials side by side on two cores, experiments one after another
        waves = -(-len(exp.trials()) // 2)
        total_s += waves * exp.stop["time_total_s"]
    assert total_s <= 70 * 60


def test_overrides_replace_seeds_runners_and_algorithms(tmp_path):
    plan = resolve_sweep(
        "seeds",
        "quick",
        algorithms=["ppo"],
        num_seeds=3,
        num_env_runners=1,
        max_concurrent_trials=1,
        storage_path=tmp_path / "x",
    )
    (exp,) = plan.experiments
    assert exp.algorithm == "ppo" and exp.seeds == (0, 1, 2)
    assert exp.num_env_runners == 1 and exp.max_concurrent_trials == 1
    assert plan.storage_path == str((tmp_path / "x").resolve())


def test_default_storage_is_results_of_the_sweep():
    assert resolve_sweep("smoke").storage_path.endswith("results/smoke")


def test_uri_storage_is_kept_verbatim():
    assert resolve_sweep("smoke", storage_path="s3://bucket/a").storage_path == "s3://bucket/a"


def test_grid_search_space_times_seeds():
    plan = resolve_sweep("ppo_lr", "quick", num_seeds=2)
    (exp,) = plan.experiments
    lrs = exp.search_space["lr"]
    assert len(exp.trials()) == 2 * len(lrs)
    assert {(t["lr"], t["seed"]) for t in exp.trials()} == {(lr, s) for lr in lrs for s in (0, 1)}


def test_deep_merge_overrides_nested_values_without_mutating():
    base = {"a": {"b": 1, "c": 2}, "d": [1]}
    merged = deep_merge(base, {"a": {"c": 3}, "d": [2]})
    assert merged == {"a": {"b": 1, "c": 3}, "d": [2]}
    assert base == {"a": {"b": 1, "c": 2}, "d": [1]}


def _write_sweep(tmp_path, body: str) -> str:
    path = tmp_path / "custom.yaml"
    path.write_text(textwrap.dedent(body))
    return str(path)


GOOD = """
env: auv_ray/PathFollowing-v0
seeds: 1
algorithms:
  ppo:
    env_config: {observation: {vector: true, image: false}}
    training: {lr: 1.0e-3}
budgets:
  quick: {stop: {training_iteration: 1}}
"""


def test_a_sweep_file_given_by_path_resolves(tmp_path):
    plan = resolve_sweep(_write_sweep(tmp_path, GOOD), "quick")
    assert plan.name == "custom" and plan.num_trials == 1


def test_an_algorithm_stop_is_merged_over_the_sweep_stop_for_that_algorithm_only(tmp_path):
    body = GOOD.replace(
        "    training: {lr: 1.0e-3}\n",
        "    training: {lr: 1.0e-3}\n    stop: {time_total_s: 60}\n"
        "  dreamerv2:\n    env_config: {observation: {image: false}}\n",
    )
    plan = resolve_sweep(_write_sweep(tmp_path, body), "quick")
    stops = {exp.algorithm: exp.stop for exp in plan.experiments}
    assert stops == {
        "ppo": {"training_iteration": 1, "time_total_s": 60},
        "dreamerv2": {"training_iteration": 1},
    }
    with pytest.raises(SweepConfigError, match=r"algorithms\.ppo\.stop\.time_total_s"):
        resolve_sweep(_write_sweep(tmp_path, body.replace("time_total_s: 60", "time_total_s: 0")))


@pytest.mark.parametrize(
    ("replace", "message"),
    [
        (("seeds: 1", "seeds: 1\nseedz: 2"), "unknown key 'custom.seedz'"),
        (("training_iteration: 1", "iterations: 1"), "stop.iterations"),
        (("training_iteration: 1", "training_iteration: -1"), "must be a number > 0, got -1"),
        (("seeds: 1", "seeds: 0"), "seeds' must be an integer >= 1, got 0"),
        (("seeds: 1", "seeds: true"), "seeds' must be an integer >= 1, got True"),
        (("ppo:", "a2c:"), "algorithms.a2c"),
        (("{vector: true, image: false}", "{vectr: true}"), "env_config"),
        (("quick:", "fast:"), "budgets.fast"),
        (("env_config:", "env_kwargs:"), "algorithms.ppo.env_kwargs"),
    ],
)
def test_bad_keys_and_values_are_rejected_by_name(tmp_path, replace, message):
    body = GOOD.replace(*replace)
    with pytest.raises(SweepConfigError) as info:
        resolve_sweep(_write_sweep(tmp_path, body), "quick")
    assert message in str(info.value)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize(
    ("replace", "message"),
    [
        (("training: {lr: 1.0e-3}", "training: {lr: 1.0e-3, lrr: 2}"), "training.lrr"),
        (
            ("training: {lr: 1.0e-3}", "training: {lr: 1.0e-3}\n    model: {hidden: [3]}"),
            "model.hidden",
        ),
        (
            ("training: {lr: 1.0e-3}", "training: {lr: 1.0e-3}\n    env_runners: {num_runners: 1}"),
            "env_runners.num_runners",
        ),
        (("training: {lr: 1.0e-3}", "training: {gamma: 0.9}"), "training.lr' must be set"),
    ],
)
def test_bad_builder_keys_are_rejected_when_the_config_is_built(tmp_path, replace, message):
    plan = resolve_sweep(_write_sweep(tmp_path, GOOD.replace(*replace)), "quick")
    (exp,) = plan.experiments
    with pytest.raises(SweepConfigError) as info:
        trial_config(exp, exp.trials()[0])
    assert message in str(info.value)
    assert main(["--sweep", str(tmp_path / "custom.yaml"), "--dry-run"]) == 2


def test_unknown_sweep_lists_the_available_ones():
    with pytest.raises(SweepConfigError, match="allowed are .*seeds"):
        resolve_sweep("no_such_sweep")


def test_unknown_budget_and_algorithm_are_rejected():
    with pytest.raises(SweepConfigError, match="budget 'huge'"):
        resolve_sweep("seeds", "huge")
    with pytest.raises(SweepConfigError, match="does not run 'dreamerv2'"):
        resolve_sweep("ppo_lr", algorithms=["dreamerv2"])


def test_dry_run_lists_trials_and_resources_without_starting_ray(capsys, tmp_path):
    import ray

    assert (
        main(
            ["--sweep", "seeds", "--budget", "quick", "--dry-run", "--storage-path", str(tmp_path)]
        )
        == 0
    )
    out = capsys.readouterr().out
    assert "sweep 'seeds' at budget 'quick': 4 trials" in out
    assert "[dreamerv2]" in out and "[ppo]" in out
    assert '"CPU": 1.0' in out
    assert f"results: {tmp_path.resolve()}/ppo" in out
    assert out.count("trial ") >= 4
    assert not ray.is_initialized()


def test_dry_run_text_matches_the_plan(tmp_path):
    plan = resolve_sweep("ppo_lr", "quick", storage_path=tmp_path)
    text = describe(plan, cpus_available=2)
    for trial in plan.experiments[0].trials():
        assert json.dumps(trial, sort_keys=True) in text
    assert "concurrent 2" in text


def test_cli_reports_a_bad_sweep_in_one_line(capsys, tmp_path):
    path = _write_sweep(tmp_path, GOOD.replace("seeds: 1", "seedz: 1"))
    assert main(["--sweep", path, "--dry-run"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: unknown key") and "\n" not in err


def test_every_sweep_has_a_quick_and_a_full_budget():
    for name in available_sweeps():
        assert {"quick", "full"} <= set(budgets_of(name)) <= set(BUDGETS), name


def test_the_seeds_sweep_keeps_the_thesis_settings_under_their_own_budget():
    (thesis,) = resolve_sweep("seeds", "thesis", algorithms=["dreamerv2"]).experiments
    (full,) = resolve_sweep("seeds", "full", algorithms=["dreamerv2"]).experiments
    table_3_7 = {"gamma": 0.995, "world_model_lr": 1e-5, "batch_size_B": 50, "train_every": 10}
    assert {k: thesis.training[k] for k in table_3_7} == table_3_7
    assert thesis.stop == full.stop == {"num_env_steps_sampled_lifetime": 1_300_000}
    for exp in (thesis, full):
        assert exp.training["model_size"] == "thesis"
        assert exp.env_config["observation"]["image"] is True
    assert full.training["gamma"] == 0.99 and full.training["train_every"] == 5
