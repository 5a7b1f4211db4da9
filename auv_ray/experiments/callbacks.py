"""RLlib callbacks of every sweep: task metrics per episode, thread limits, where a trial ran.

Per finished episode the env runners log ``success_rate`` (goal without collision),
``collision_rate``, ``progress_mean``, ``cross_track_error_m_mean`` and ``episode_length_mean``;
RLlib reports them as ``env_runners/<name>``, the mean over the episodes that ended in that
iteration (NaN when none did, like RLlib's own ``episode_return_mean``). World-model metrics of
DreamerV2 come from its learner.

Each training result also gets top-level keys that are safe to rank and stop on:
``success_rate``, ``collision_rate``, ``progress_mean`` and ``episode_return_mean`` are means over
the most recent ``RECENT_EPISODES`` (100) finished episodes, whole iterations weighted by their
episode counts, so they are defined in iterations in which no episode ended and NaN only before
the first one (Tune ranks NaN lowest); after a restore the window starts afresh.
``checkpoint_score``, what checkpoints are ranked by, is that success rate with ties broken by
progress. ``node_id`` names the Ray node the trial ran on.
"""

from __future__ import annotations

import math
from collections import deque
from typing import Any

from ray.rllib.callbacks.callbacks import RLlibCallback
from ray.rllib.utils.metrics import ENV_RUNNER_RESULTS

from auv_ray.envs.episode_metrics import EpisodeOutcome, EpisodeTally
from auv_ray.experiments.threads import limit_torch_threads

_TALLY_KEY = "auv_ray_tally"
# Episode metric name -> how to read it from an outcome.
EPISODE_METRICS = {
    "success_rate": lambda o: float(o.success),
    "collision_rate": lambda o: float(o.collision),
    "progress_mean": lambda o: o.progress,
    "cross_track_error_m_mean": lambda o: o.mean_cross_track_error_m,
    "episode_length_mean": lambda o: float(o.length),
}
CARRIED_METRICS = ("success_rate", "collision_rate", "progress_mean", "episode_return_mean")
# Episodes every rate is averaged over: the top-level recent means and the env runners'
# own metrics (metrics_num_episodes_for_smoothing of every sweep trial).
RECENT_EPISODES = 100
# checkpoint_score = success_rate + PROGRESS_TIE_BREAK * progress_mean: ranks by the success rate
# (one episode in 100 moves it by 0.01, more than any progress), ties broken by path progress, so
# that training episodes cut short (where success is impossible) still rank their checkpoints.
PROGRESS_TIE_BREAK = 1e-3


def checkpoint_score(success_rate: float, progress_mean: float) -> float:
    """The value checkpoints are ranked by: success first, then progress along the path."""
    if not math.isfinite(success_rate):
        return math.nan
    progress = progress_mean if math.isfinite(progress_mean) else 0.0
    return success_rate + PROGRESS_TIE_BREAK * progress


def episode_metric_values(outcome: EpisodeOutcome) -> dict[str, float]:
    """The per-episode values the env runners average."""
    return {name: read(outcome) for name, read in EPISODE_METRICS.items()}


class RecentEpisodeMeans:
    """Means of ``CARRIED_METRICS`` over the most recent ``episodes`` finished episodes, built
    from per-iteration means and episode counts (``env_runners/num_episodes``)."""

    def __init__(self, episodes: int = RECENT_EPISODES) -> None:
        self.episodes = episodes
        self._history: dict[str, deque[tuple[float, int]]] = {k: deque() for k in CARRIED_METRICS}

    def update(self, result: dict[str, Any]) -> None:
        """Add this iteration's means and write the recent means into ``result`` (top level)."""
        runner_results = result.get(ENV_RUNNER_RESULTS) or {}
        count = int(runner_results.get("num_episodes") or 0)
        for key in CARRIED_METRICS:
            history = self._history[key]
            value = runner_results.get(key)
            if count > 0 and value is not None and math.isfinite(float(value)):
                history.append((float(value), count))
                while sum(n for _, n in history) - history[0][1] >= self.episodes:
                    history.popleft()
            total = sum(n for _, n in history)
            result[key] = sum(v * n for v, n in history) / total if total else math.nan
        result["checkpoint_score"] = checkpoint_score(
            result["success_rate"], result["progress_mean"]
        )


class EnvMetricsCallback(RLlibCallback):
    """Logs the task metrics of every episode and annotates each training result."""

    def __init__(self) -> None:
        super().__init__()
        self._recent = RecentEpisodeMeans()

    def on_algorithm_init(self, *, algorithm, metrics_logger=None, **kwargs) -> None:
        limit_torch_threads()

    def on_environment_created(
        self, *, env_runner, metrics_logger=None, env, env_context, **kwargs
    ) -> None:
        limit_torch_threads()

    def on_episode_step(self, *, episode, **kwargs) -> None:
        tally = _tally_of(episode)
        tally.add_step(episode.get_infos(-1), episode.get_rewards(-1))
        episode.custom_data[_TALLY_KEY] = tally.to_state()

    def on_episode_end(self, *, episode, env_runner=None, metrics_logger=None, **kwargs) -> None:
        outcome = _tally_of(episode).outcome(final_info=episode.get_infos(-1))
        window = (
            env_runner.config.metrics_num_episodes_for_smoothing if env_runner else RECENT_EPISODES
        )
        for name, value in episode_metric_values(outcome).items():
            metrics_logger.log_value(name, value, reduce="mean", window=window)

    def on_train_result(self, *, algorithm, metrics_logger=None, result, **kwargs) -> None:
        self._recent.update(result)
        result["node_id"] = _current_node_id()


def _tally_of(episode) -> EpisodeTally:
    """The running tally kept in the episode's ``custom_data`` (copied along when RLlib cuts
    an episode into chunks)."""
    state = episode.custom_data.get(_TALLY_KEY)
    return EpisodeTally.from_state(state) if state else EpisodeTally()


def _current_node_id() -> str:
    import ray

    return ray.get_runtime_context().get_node_id() if ray.is_initialized() else ""
