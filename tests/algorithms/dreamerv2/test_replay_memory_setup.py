"""DreamerV2 setup checks the replay's memory budget; the replay's bytes are a metric.

Slow tier (starts Ray). Pendulum with the nano model: a capacity of 10^12 rows (20 TB) cannot fit
any machine, and since the replay grows on demand it costs nothing when the check is overridden.
"""

import pytest
import ray
import torch

from auv_ray.algorithms.dreamerv2.replay_budget import ReplayMemoryError, row_bytes

pytestmark = pytest.mark.slow

HUGE_CAPACITY = 10**12


@pytest.fixture(scope="module", autouse=True)
def ray_session():
    torch.set_num_threads(1)
    ray.init(num_cpus=2, include_dashboard=False)
    yield
    ray.shutdown()


def test_a_replay_that_cannot_fit_is_refused_at_setup(nano_config):
    with pytest.raises(ReplayMemoryError, match=r"replay_capacity=1000000000000 needs .* limit"):
        nano_config(replay_capacity=HUGE_CAPACITY).build_algo()


def test_the_override_proceeds_and_the_replay_bytes_are_reported(nano_config):
    algo = nano_config(replay_capacity=HUGE_CAPACITY, replay_memory_check=False).build_algo()
    try:
        result = algo.train()
    finally:
        replay = algo.replay_buffer
        algo.stop()
    size = row_bytes(replay.observation_space, replay.action_space)
    assert result["replay_num_rows"] == replay.get_num_timesteps() > 0
    assert result["replay_num_bytes"] == replay.get_num_bytes()
    assert replay.get_num_bytes() >= replay.get_num_timesteps() * size
