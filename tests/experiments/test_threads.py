"""$AUV_RAY_TORCH_THREADS: parsed with a clear error, passed on to every Ray worker."""

from __future__ import annotations

import dataclasses

import pytest
import torch

from auv_ray.experiments import cluster, dreamer
from auv_ray.experiments.sweeps import resolve_sweep
from auv_ray.experiments.threads import TORCH_THREADS_ENV, limit_torch_threads, torch_threads
from auv_ray.tune import main


def test_one_thread_by_default(monkeypatch):
    monkeypatch.delenv(TORCH_THREADS_ENV, raising=False)
    assert torch_threads() == 1


def test_the_variable_sets_the_thread_count(monkeypatch):
    before = torch.get_num_threads()
    monkeypatch.setenv(TORCH_THREADS_ENV, "2")
    try:
        assert torch_threads() == 2
        limit_torch_threads()
        assert torch.get_num_threads() == 2
    finally:
        torch.set_num_threads(before)


@pytest.mark.parametrize("raw", ["0", "-1", "two", "1.5", ""])
def test_a_bad_value_names_the_variable_and_what_is_allowed(monkeypatch, raw):
    monkeypatch.setenv(TORCH_THREADS_ENV, raw)
    with pytest.raises(ValueError, match=f"{TORCH_THREADS_ENV}='{raw}' must be an integer >= 1"):
        torch_threads()


def test_the_cli_rejects_a_bad_value_before_ray_starts(monkeypatch, capsys, tmp_path):
    monkeypatch.setenv(TORCH_THREADS_ENV, "many")
    assert main(["--sweep", "smoke", "--storage-path", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        f"error: {TORCH_THREADS_ENV}='many' must be an integer >= 1 (torch threads per process)"
    ]
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("address", [None, "auto"])
def test_ray_workers_get_the_thread_count(monkeypatch, address):
    import ray

    calls = []
    monkeypatch.setenv(TORCH_THREADS_ENV, "2")
    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    monkeypatch.setattr(ray, "is_initialized", lambda: False)
    monkeypatch.setattr(ray, "init", lambda **kwargs: calls.append(kwargs))
    monkeypatch.setattr(ray, "cluster_resources", lambda: {"CPU": 2.0})
    assert cluster.start_ray(address) == {"CPU": 2.0}
    env_vars = calls[0]["runtime_env"]["env_vars"]
    assert env_vars[TORCH_THREADS_ENV] == "2"
    assert env_vars["OMP_NUM_THREADS"] == "1"


@pytest.mark.slow
def test_a_trial_and_its_learner_take_the_thread_count(monkeypatch, tmp_path):
    """The DreamerV2 learner sets its own thread count when it is built; the trial's
    ``on_algorithm_init`` callback runs after that, so the variable wins in the trial process."""
    import ray

    from auv_ray.experiments.environments import register_experiment_env
    from auv_ray.experiments.runner import trial_config
    from auv_ray.experiments.sweeps import resolve_sweep

    before = torch.get_num_threads()
    monkeypatch.setenv(TORCH_THREADS_ENV, "2")
    plan = resolve_sweep("smoke", storage_path=tmp_path)
    exp = next(e for e in plan.experiments if e.algorithm == "dreamerv2")
    register_experiment_env(exp.env)
    config = trial_config(exp, exp.trials()[0]).env_runners(num_env_runners=0)
    ray.init(num_cpus=2, include_dashboard=False)
    algo = None
    try:
        torch.set_num_threads(1)
        algo = config.build_algo()
        assert torch.get_num_threads() == 2
    finally:
        if algo is not None:
            algo.stop()
        ray.shutdown()
        torch.set_num_threads(before)


def test_dreamer_learners_take_the_thread_count_unless_the_sweep_sets_one(monkeypatch):
    # Remote learners (num_learners >= 1) set their threads from the config, not the variable.
    (plan,) = resolve_sweep("seeds", "quick", algorithms=["dreamerv2"]).experiments
    monkeypatch.setenv(TORCH_THREADS_ENV, "2")
    assert dreamer.build_config(plan, seed=0).torch_num_threads == 2
    monkeypatch.delenv(TORCH_THREADS_ENV)
    assert dreamer.build_config(plan, seed=0).torch_num_threads == 1
    monkeypatch.setenv(TORCH_THREADS_ENV, "2")
    pinned = dataclasses.replace(plan, training={**plan.training, "torch_num_threads": 1})
    assert dreamer.build_config(pinned, seed=0).torch_num_threads == 1
