"""RLlib callbacks of every sweep: task metrics per episode, thread limits, where a trial ran.

Per finished episode the env runners log (means over the last ``window`` episodes, reported as
``env_runners/<name>``): ``success_rate`` (goal without collision), ``collision_rate``,
``progress_mean``, ``cross_track_error_m_mean`` and ``episode_length_mean``. World-model metrics
of DreamerV2 come from its learner.

Each training result also gets top-level keys that are safe to rank and stop on:
``success_rate``, ``collision_rate`` and ``episode_return_mean`` carry the latest finite
env-runner value forward through iterations in which no episode ended (they are NaN only before
the first finished episode, which Tune ranks lowest), and ``node_id`` names the Ray node the
trial ran on.
"""

from __future__ import annotations

import math
import os
from typing import Any

from ray.rllib.callbacks.callbacks import RLlibCallback

from auv_ray.experiments.episode_metrics import EpisodeOutcome, EpisodeTally

_TALLY_KEY = "auv_ray_tally"
ENV_RUNNER_RESULTS = "env_runners"
# Episode metric name -> how to read it from an outcome.
EPISODE_METRICS = {
    "success_rate": lambda o: float(o.success),
    "collision_rate": lambda o: float(o.collision),
    "progress_mean": lambda o: o.progress,
    "cross_track_error_m_mean": lambda o: o.mean_cross_track_error_m,
    "episode_length_mean": lambda o: float(o.length),
}
CARRIED_METRICS = ("success_rate", "collision_rate", "episode_return_mean")
TORCH_THREADS_ENV = "AUV_RAY_TORCH_THREADS"


def limit_torch_threads() -> None:
    """One intra-op thread (or ``$AUV_RAY_TORCH_THREADS``): oversubscription costs 20x on 2 cores."""
    import torch

    torch.set_num_threads(int(os.environ.get(TORCH_THREADS_ENV, "1")))


def episode_metric_values(outcome: EpisodeOutcome) -> dict[str, float]:
    """The per-episode values the env runners average."""
    return {name: read(outcome) for name, read in EPISODE_METRICS.items()}


def carry_forward(result: dict[str, Any], last: dict[str, float]) -> dict[str, float]:
    """Top-level copies of ``result['env_runners'][CARRIED_METRICS]``, else the ``last`` values.

    Returns the updated memory of the latest finite values; writes the keys into ``result``.
    """
    runner_results = result.get(ENV_RUNNER_RESULTS) or {}
    memory = dict(last)
    for key in CARRIED_METRICS:
        value = runner_results.get(key)
        if value is not None and math.isfinite(float(value)):
            memory[key] = float(value)
        result[key] = memory.get(key, math.nan)
    return memory


class EnvMetricsCallback(RLlibCallback):
    """Logs the task metrics of every episode and annotates each training result."""

    def __init__(self) -> None:
        super().__init__()
        self._carried: dict[str, float] = {}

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
        window = env_runner.config.metrics_num_episodes_for_smoothing if env_runner else 100
        for name, value in episode_metric_values(outcome).items():
            metrics_logger.log_value(name, value, reduce="mean", window=window)

    def on_train_result(self, *, algorithm, metrics_logger=None, result, **kwargs) -> None:
        self._carried = carry_forward(result, self._carried)
        result["node_id"] = _current_node_id()


def _tally_of(episode) -> EpisodeTally:
    """The running tally kept in the episode's ``custom_data`` (copied along when RLlib cuts
    an episode into chunks)."""
    state = episode.custom_data.get(_TALLY_KEY)
    return EpisodeTally.from_state(state) if state else EpisodeTally()


def _current_node_id() -> str:
    import ray

    return ray.get_runtime_context().get_node_id() if ray.is_initialized() else ""
