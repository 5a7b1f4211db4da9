"""$AUV_RAY_TORCH_THREADS: parsed with a clear error, passed on to every Ray worker."""

from __future__ import annotations

import pytest
import torch

from auv_ray.experiments import cluster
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
