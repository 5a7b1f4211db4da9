"""How much memory a DreamerV2 replay will take, checked before it is filled.

A replay row holds one observation (every array of the observation space at its own dtype), the
previous action (``float32``, one-hot for ``Discrete``) and the reward (``float32``), exactly as
:class:`~auv_ray.algorithms.dreamerv2.replay.DreamerReplayBuffer` stores it. With the 64×64×3
image a row is ~12 KiB, so ``replay_capacity`` rows can outgrow the machine hours into a run,
when the OOM killer takes the trial. :func:`check_replay_memory` compares
``capacity × row bytes`` with the memory available to this process at algorithm setup and
refuses with one line naming ``replay_capacity``, the estimate and the limit.

The limit is a fraction (:data:`MEMORY_FRACTION`) of the memory available: the rest is for the
model, the optimizers, the episodes in flight, a replay that is pickled into a checkpoint
(``store_replay_in_checkpoint`` copies it once) and the per-episode arrays, which grow by
doubling. Trials that run side by side on one machine each see the same available memory, so
size ``replay_capacity × concurrent trials`` with the figure this module gives.
"""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np

MEMORY_FRACTION = 0.5
_FLOAT32_BYTES = 4
_UNLIMITED = 1 << 60  # cgroup files say "max" or a huge number when no limit is set


class ReplayMemoryError(ValueError):
    """The configured replay would not fit into the memory available; one-line message."""


def _space_bytes(space: gym.Space) -> int:
    if isinstance(space, gym.spaces.Dict):
        return sum(_space_bytes(s) for s in space.spaces.values())
    # A Box (check_spaces): Space.shape is None only for spaces without a fixed shape
    return int(np.prod(space.shape, dtype=np.int64)) * np.dtype(space.dtype).itemsize  # type: ignore[arg-type]


def _action_width(action_space: gym.Space) -> int:
    if isinstance(action_space, gym.spaces.Discrete):
        return int(action_space.n)
    return int(np.prod(action_space.shape, dtype=np.int64))  # type: ignore[arg-type]


def row_bytes(observation_space: gym.Space, action_space: gym.Space) -> int:
    """Bytes of one replay row: observation, previous action and reward."""
    return (
        _space_bytes(observation_space)
        + _action_width(action_space) * _FLOAT32_BYTES
        + _FLOAT32_BYTES
    )


def _read_int(path: Path) -> int | None:
    try:
        text = path.read_text().strip()
    except OSError:
        return None
    return int(text) if text.isdigit() else None


def _cgroup_room_bytes(root: Path) -> int | None:
    """Limit minus usage of this process's cgroup (v2, else v1); None if unlimited/unknown."""
    for limit_file, usage_file in (
        (root / "memory.max", root / "memory.current"),
        (root / "memory" / "memory.limit_in_bytes", root / "memory" / "memory.usage_in_bytes"),
    ):
        limit = _read_int(limit_file)
        if limit is not None and limit < _UNLIMITED:
            return max(limit - (_read_int(usage_file) or 0), 0)
    return None


def _meminfo_available_bytes(meminfo: Path) -> int | None:
    try:
        for line in meminfo.read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        return None
    return None


def available_memory_bytes(
    *, meminfo: Path = Path("/proc/meminfo"), cgroup_root: Path = Path("/sys/fs/cgroup")
) -> int | None:
    """Memory this process can still allocate: the smaller of the machine's ``MemAvailable``
    and its cgroup's room (a container's or Kubernetes pod's limit); None where unknown."""
    known = [
        b
        for b in (_meminfo_available_bytes(meminfo), _cgroup_room_bytes(cgroup_root))
        if b is not None
    ]
    return min(known) if known else None


def check_replay_memory(
    capacity: int,
    observation_space: gym.Space,
    action_space: gym.Space,
    *,
    available_bytes: int | None,
) -> int:
    """Raise :class:`ReplayMemoryError` if ``capacity`` rows exceed the memory limit.

    Returns the estimate in bytes. ``available_bytes=None`` (unknown) skips the check.
    """
    estimate = int(capacity) * row_bytes(observation_space, action_space)
    if available_bytes is None:
        return estimate
    limit = int(available_bytes * MEMORY_FRACTION)
    if estimate > limit:
        fitting = limit // row_bytes(observation_space, action_space)
        raise ReplayMemoryError(
            f"replay_capacity={capacity} needs {_gib(estimate)} "
            f"({row_bytes(observation_space, action_space)} B per row), more than the limit "
            f"{_gib(limit)} ({MEMORY_FRACTION:.0%} of {_gib(available_bytes)} available); "
            f"use replay_capacity <= {fitting} or replay_memory_check=False to proceed anyway"
        )
    return estimate


def _gib(num_bytes: int) -> str:
    return f"{num_bytes / 2**30:.2f} GiB" if num_bytes >= 2**20 else f"{num_bytes} B"


def format_figure(capacity: int, observation_space: gym.Space, action_space: gym.Space) -> str:
    """``"<row> B/row, <total> GB"`` (``MB`` below 1 GB): the figure the sweep files quote next
    to replay_capacity."""
    size = row_bytes(observation_space, action_space)
    total = capacity * size
    if total < 1e9:
        return f"{size} B/row, {total / 1e6:.0f} MB"
    return f"{size} B/row, {total / 1e9:.1f} GB"
