"""The Pendulum peer check trains both Dreamers at the ratio it names and summarizes honestly."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

import pendulum_peers  # noqa: E402

from auv_ray.experiments import dreamerv3  # noqa: E402


@pytest.mark.parametrize("ratio", [32, 128])
def test_both_algorithms_replay_the_same_steps_per_env_step(ratio):
    ours = pendulum_peers.plan_for("dreamerv2", ratio, eval_every=1000)
    assert ours.env == "Pendulum-v1" and ours.training["training_ratio"] == ratio
    assert "train_every" not in ours.training  # the ratio, not the every-5 schedule
    peer = pendulum_peers.plan_for("dreamerv3", ratio, eval_every=1000)
    assert peer.env == "Pendulum-v1" and peer.training["training_ratio"] == ratio
    assert peer.training["model_size"] == "XS"  # the contenders sweep's RLlib default
    config = dreamerv3.build_config(peer, seed=0)
    assert dreamerv3.trial_errors(config) == []  # RLlib 2.60 keeps this ratio
    replayed = config.batch_size_B * config.batch_length_T
    assert config.get_rollout_fragment_length() * ratio == replayed


def test_a_ratio_dreamerv3_cannot_keep_is_refused_in_one_line():
    with pytest.raises(SystemExit) as info:
        pendulum_peers.plan_for("dreamerv3", 100, eval_every=1000)
    message = str(info.value)
    assert "--training-ratio 100 must divide DreamerV3's B x T = 1024" in message
    assert "\n" not in message


def _rows(returns_by_steps: dict[int, float]) -> list[dict]:
    return [
        {
            "env_steps": s,
            "wall_s": 60.0 * i,
            "updates": 0,
            "eval_episodes": 10,
            "eval_return_mean": r,
        }
        for i, (s, r) in enumerate(sorted(returns_by_steps.items()), start=1)
    ]


def test_return_at_takes_the_evaluation_at_or_just_before_the_milestone():
    rows = _rows({1010: -1200.0, 5010: -600.0, 10010: -300.0})
    assert pendulum_peers.return_at(rows, 5000) == -600.0  # 5,010 is within 10 %
    assert pendulum_peers.return_at(rows, 10_000) == -300.0
    assert math.isnan(pendulum_peers.return_at(rows, 15_000))  # not reached: no number


def test_the_summary_means_the_seeds_and_says_when_the_target_was_not_reached():
    found = {
        "dreamerv2_ratio32": {
            0: _rows({5010: -500.0, 10010: -350.0}),
            1: _rows({5010: -300.0, 10010: -200.0}),
        },
        "dreamerv3_ratio32": {0: _rows({5120: -1100.0, 10240: -900.0})},
    }
    rows = pendulum_peers.summary_rows(found, [5000, 10_000])
    mean = next(r for r in rows if r["label"] == "dreamerv2_ratio32" and r["seed"] == "mean")
    assert mean["return_5000"] == -400.0 and mean["return_10000"] == -275.0
    assert mean["first_above_target"] == (10010 + 5010) / 2
    peer = next(r for r in rows if r["label"] == "dreamerv3_ratio32" and r["seed"] == "mean")
    assert peer["first_above_target"] is None
    table = "\n".join(pendulum_peers.markdown(rows, [5000, 10_000]))
    assert "| dreamerv3_ratio32 | **mean** | -1100 | -900 | not yet |" in table
