"""Progress over evaluation episodes: small chunks, records as they finish, a bar on terminals."""

from __future__ import annotations

import io
from types import SimpleNamespace

from auv_ray import evaluate
from auv_ray.evaluation import rollout


def test_chunks_of_one_cover_every_episode_once():
    jobs = rollout.split_jobs(
        "m", "e", {}, episodes=7, base_seed=10, num_workers=3, record_below=2, chunk_size=1
    )
    assert [job.indices for job in jobs] == [(i,) for i in range(7)]
    per_worker = rollout.split_jobs(
        "m", "e", {}, episodes=7, base_seed=10, num_workers=3, record_below=2
    )
    assert sum(len(job.indices) for job in per_worker) == 7 and len(per_worker) == 3


def test_each_finished_chunk_is_reported_and_the_records_come_back_in_order(monkeypatch):
    def fake_run_job(job):
        return [
            SimpleNamespace(index=i, outcome=SimpleNamespace(success=i % 2 == 0))
            for i in job.indices
        ]

    monkeypatch.setattr(rollout, "run_job", fake_run_job)
    jobs = rollout.split_jobs(
        "m", "e", {}, episodes=5, base_seed=0, num_workers=1, record_below=0, chunk_size=2
    )
    seen = []
    records = rollout.run_jobs(jobs, num_workers=1, on_chunk=lambda chunk: seen.append(len(chunk)))
    assert sum(seen) == 5 and max(seen) <= 2 and len(seen) == 3
    assert [r.index for r in records] == [0, 1, 2, 3, 4]


def test_the_bar_is_quiet_when_stdout_is_not_a_terminal(monkeypatch, capsys):
    with evaluate._Progress(10, "ppo") as bar:
        assert not bar.shown
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err == ""


def test_the_bar_shows_the_running_success_rate_on_a_terminal(monkeypatch):
    monkeypatch.setattr(evaluate.sys.stdout, "isatty", lambda: True, raising=False)
    err = io.StringIO()
    monkeypatch.setattr(evaluate.sys, "stderr", err)
    records = [
        SimpleNamespace(outcome=SimpleNamespace(success=s)) for s in (True, False, True, True)
    ]
    with evaluate._Progress(4, "ppo") as bar:
        assert bar.shown
        bar.update(records[:2])
        bar.update(records[2:])
        assert (bar.done, bar.successes) == (4, 3)
    assert "success 75 %" in err.getvalue()
