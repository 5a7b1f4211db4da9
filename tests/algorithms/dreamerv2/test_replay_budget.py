"""Replay memory budget: bytes per row from the spaces, the setup check and its limits."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from auv_ray.algorithms.dreamerv2.replay import DreamerReplayBuffer
from auv_ray.algorithms.dreamerv2.replay_budget import (
    MEMORY_FRACTION,
    ReplayMemoryError,
    available_memory_bytes,
    check_replay_memory,
    format_figure,
    row_bytes,
)
from tests.algorithms.dreamerv2.test_replay import ACT_SPACE, OBS_SPACE, make_episode

IMAGE_OBS = gym.spaces.Dict(
    {
        "dense": gym.spaces.Box(-1.0, 1.0, (7,), np.float32),
        "image": gym.spaces.Box(0, 255, (64, 64, 3), np.uint8),
    }
)
ACTIONS = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)


def test_row_bytes_count_every_stored_array():
    assert row_bytes(IMAGE_OBS, ACTIONS) == 64 * 64 * 3 + 7 * 4 + 2 * 4 + 4
    vector = gym.spaces.Box(-1.0, 1.0, (3,), np.float64)
    assert row_bytes(vector, gym.spaces.Discrete(5)) == 3 * 8 + 5 * 4 + 4  # one-hot actions


def test_row_bytes_match_what_the_buffer_allocates():
    replay = DreamerReplayBuffer(OBS_SPACE, ACT_SPACE, capacity=1000, seed=0)
    size = row_bytes(OBS_SPACE, ACT_SPACE)
    assert replay.get_num_bytes() == 0
    replay.add([make_episode(0, 63, terminated=True)])  # 64 rows: the initial arrays, full
    assert replay.get_num_timesteps() == 64 and replay.get_num_bytes() == 64 * size
    replay.add([make_episode(100, 200, terminated=True)])
    assert replay.get_num_bytes() >= replay.get_num_timesteps() * size


def test_check_refuses_a_capacity_above_the_limit_naming_estimate_and_limit():
    available = 16 * 2**30
    fitting = int(available * MEMORY_FRACTION) // row_bytes(IMAGE_OBS, ACTIONS)
    assert check_replay_memory(fitting, IMAGE_OBS, ACTIONS, available_bytes=available) == (
        fitting * row_bytes(IMAGE_OBS, ACTIONS)
    )
    with pytest.raises(ReplayMemoryError) as refused:
        check_replay_memory(1_000_000, IMAGE_OBS, ACTIONS, available_bytes=available)
    message = str(refused.value)
    assert "\n" not in message
    assert message.startswith("replay_capacity=1000000 needs 11.48 GiB (12328 B per row)")
    assert "limit 8.00 GiB (50% of 16.00 GiB available)" in message
    assert f"replay_capacity <= {fitting}" in message and "replay_memory_check=False" in message


def test_unknown_memory_skips_the_check():
    assert check_replay_memory(10**12, IMAGE_OBS, ACTIONS, available_bytes=None) > 2**40


def _write(path, text):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)


def test_available_memory_is_the_smaller_of_meminfo_and_the_cgroup_room(tmp_path):
    meminfo = tmp_path / "meminfo"
    _write(meminfo, "MemTotal:  32000000 kB\nMemAvailable:  20000000 kB\n")
    cgroup = tmp_path / "cgroup"
    cgroup.mkdir()
    assert available_memory_bytes(meminfo=meminfo, cgroup_root=cgroup) == 20000000 * 1024
    _write(cgroup / "memory.max", "max\n")
    _write(cgroup / "memory.current", "1000\n")
    assert available_memory_bytes(meminfo=meminfo, cgroup_root=cgroup) == 20000000 * 1024
    _write(cgroup / "memory.max", str(8 * 2**30))  # a pod's limit, 1000 B already used
    assert available_memory_bytes(meminfo=meminfo, cgroup_root=cgroup) == 8 * 2**30 - 1000
    v1 = tmp_path / "v1"
    _write(v1 / "memory" / "memory.limit_in_bytes", str(2**30))
    _write(v1 / "memory" / "memory.usage_in_bytes", str(2**29))
    assert available_memory_bytes(meminfo=meminfo, cgroup_root=v1) == 2**29
    assert available_memory_bytes(meminfo=tmp_path / "none", cgroup_root=tmp_path / "none") is None


def test_this_machine_reports_its_memory():
    available = available_memory_bytes()
    assert available is None or available > 0


def test_figure_format():
    assert format_figure(500_000, IMAGE_OBS, ACTIONS) == "12328 B/row, 6.2 GB"
