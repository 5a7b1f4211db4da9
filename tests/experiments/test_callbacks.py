"""Env-metrics callback: per-episode aggregation on fake episodes, carried-forward rates."""

from __future__ import annotations

import math

import pytest

from auv_ray.envs.episode_metrics import EpisodeTally
from auv_ray.experiments.callbacks import (
    EnvMetricsCallback,
    RecentEpisodeMeans,
    checkpoint_score,
)


class FakeEpisode:
    """The slice of RLlib's SingleAgentEpisode the callback uses."""

    def __init__(self):
        self.custom_data = {}
        self._infos = []
        self._rewards = []

    def step(self, info, reward):
        self._infos.append(info)
        self._rewards.append(reward)

    def get_infos(self, index):
        return self._infos[index]

    def get_rewards(self, index):
        return self._rewards[index]


class FakeMetricsLogger:
    def __init__(self):
        self.logged = {}

    def log_value(self, key, value, reduce, window):
        assert reduce == "mean" and window >= 1
        self.logged.setdefault(key, []).append(value)

    def mean(self, key):
        values = self.logged[key]
        return sum(values) / len(values)


def _info(cte, progress=0.1, collision=False, goal=False):
    return {
        "cross_track_error": cte,
        "progress": progress,
        "collision": collision,
        "reached_goal": goal,
    }


def _run(callback, logger, steps, final):
    episode = FakeEpisode()
    for cte, reward in steps:
        episode.step(_info(cte), reward)
        callback.on_episode_step(episode=episode, metrics_logger=logger, env_index=0)
    episode.step(final, 1.0)
    callback.on_episode_step(episode=episode, metrics_logger=logger, env_index=0)
    callback.on_episode_end(episode=episode, metrics_logger=logger, env_index=0)


def test_episode_metrics_are_aggregated_over_fake_episodes():
    callback, logger = EnvMetricsCallback(), FakeMetricsLogger()
    _run(callback, logger, [(2.0, -1.0), (-4.0, -1.0)], _info(6.0, 1.0, goal=True))  # success
    _run(callback, logger, [(10.0, 0.5)], _info(-10.0, 0.4, collision=True))  # collision
    _run(callback, logger, [(1.0, 0.0)] * 3, _info(1.0, 0.6, collision=True, goal=True))
    assert logger.mean("success_rate") == pytest.approx(1 / 3)
    assert logger.mean("collision_rate") == pytest.approx(2 / 3)
    assert logger.mean("progress_mean") == pytest.approx((1.0 + 0.4 + 0.6) / 3)
    # mean |CTE| per episode: (2+4+6)/3 = 4, (10+10)/2 = 10, 1
    assert logger.mean("cross_track_error_m_mean") == pytest.approx((4 + 10 + 1) / 3)
    assert logger.logged["episode_length_mean"] == [3, 2, 4]


def test_tally_survives_episode_chunking_through_custom_data():
    tally = EpisodeTally()
    tally.add_step(_info(3.0), 2.0)
    restored = EpisodeTally.from_state(tally.to_state())
    restored.add_step(_info(-1.0, 1.0, goal=True), 3.0)
    outcome = restored.outcome()
    assert outcome.success and not outcome.collision
    assert outcome.length == 2 and outcome.episode_return == 5.0
    assert outcome.mean_cross_track_error_m == 2.0


def test_empty_tally_has_nan_cross_track_error():
    assert math.isnan(EpisodeTally().outcome({}).mean_cross_track_error_m)


def _iteration(count, **means):
    return {"env_runners": {"num_episodes": count, **means}}


def test_recent_means_weight_iterations_and_survive_iterations_without_episodes():
    recent = RecentEpisodeMeans(episodes=10)
    recent.update(result := _iteration(0))
    assert math.isnan(result["success_rate"]) and math.isnan(result["collision_rate"])
    recent.update(result := _iteration(4, success_rate=0.5, collision_rate=0.25))
    assert (result["success_rate"], result["collision_rate"]) == (0.5, 0.25)
    recent.update(result := _iteration(0, success_rate=math.nan))  # no episode ended
    assert result["success_rate"] == 0.5
    recent.update(
        result := _iteration(2, success_rate=1.0, collision_rate=0.0, episode_return_mean=-3.0)
    )
    assert result["success_rate"] == pytest.approx((4 * 0.5 + 2 * 1.0) / 6)
    assert result["episode_return_mean"] == -3.0
    # the oldest iteration drops out once the newer ones hold the whole window
    recent.update(result := _iteration(10, success_rate=0.0, collision_rate=1.0))
    assert result["success_rate"] == 0.0 and result["collision_rate"] == 1.0


def test_train_result_gets_rates_and_node_id():
    callback = EnvMetricsCallback()
    result = {"env_runners": {"num_episodes": 3, "success_rate": 0.2, "collision_rate": 0.1}}
    callback.on_train_result(algorithm=None, result=result)
    assert result["success_rate"] == pytest.approx(0.2) and "node_id" in result


def test_checkpoint_score_ranks_by_success_then_progress():
    # one more success in 100 episodes outranks any progress
    assert checkpoint_score(0.01, 0.0) > checkpoint_score(0.0, 1.0)
    # with training episodes cut short success is 0 everywhere: progress decides
    assert checkpoint_score(0.0, 0.3) > checkpoint_score(0.0, 0.1) > checkpoint_score(0.0, 0.0)
    assert math.isnan(checkpoint_score(math.nan, 0.5))  # before the first finished episode
    recent = RecentEpisodeMeans(episodes=10)
    recent.update(result := _iteration(5, success_rate=0.0, progress_mean=0.2))
    assert result["progress_mean"] == 0.2
    assert result["checkpoint_score"] == pytest.approx(0.0002)
