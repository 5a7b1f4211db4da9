"""An env wrapper that crashes on purpose, to test that a sweep recovers from failures.

Enabled by the env-config option ``fault_injection``::

    fault_injection:
      after_steps: 50          # raise at this step of a chosen episode
      episodes: [1]            # 0-based episode indices (per env copy) that crash
      marker_dir: /tmp/faults  # one marker file per crashed episode index lives here

Each chosen episode index crashes at most once in the whole run, across every env copy and across
restarts of the trial: the first env to reach it creates ``marker_dir/episode_<k>`` atomically
and raises; later envs (and the restarted trial, whose episode counter starts again from 0) see
the marker and carry on. Modelled on RLlib's crashing CartPole example.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import gymnasium as gym

from auv_ray.config_rules import NON_NEGATIVE_INT, POSITIVE_INT

FAULT_INJECTION_KEY = "fault_injection"
_FAULT_KEYS = ("after_steps", "episodes", "marker_dir")


class InjectedFault(RuntimeError):
    """The deliberate failure raised by :class:`FaultInjectionWrapper`."""


def validate_fault_config(option: Any) -> dict[str, Any]:
    """The option with its types checked; a one-line error names the bad key."""
    if not isinstance(option, dict):
        raise ValueError(f"'{FAULT_INJECTION_KEY}' must be a mapping with keys {_FAULT_KEYS}")
    for key in option:
        if key not in _FAULT_KEYS:
            raise ValueError(
                f"unknown key '{FAULT_INJECTION_KEY}.{key}' (allowed: {', '.join(_FAULT_KEYS)})"
            )
    for key in _FAULT_KEYS:
        if key not in option:
            raise ValueError(f"'{FAULT_INJECTION_KEY}.{key}' is required")
    after_steps, episodes = option["after_steps"], option["episodes"]
    if not POSITIVE_INT.contains(after_steps):
        raise ValueError(f"'{FAULT_INJECTION_KEY}.after_steps' must be an integer >= 1")
    if not isinstance(episodes, list) or not all(NON_NEGATIVE_INT.contains(k) for k in episodes):
        raise ValueError(f"'{FAULT_INJECTION_KEY}.episodes' must be a list of integers >= 0")
    return {
        "after_steps": after_steps,
        "episodes": list(episodes),
        "marker_dir": str(option["marker_dir"]),
    }


class FaultInjectionWrapper(gym.Wrapper):
    """Raises :class:`InjectedFault` after ``after_steps`` steps of each chosen episode, once."""

    def __init__(self, env: gym.Env, after_steps: int, episodes: list[int], marker_dir: str):
        super().__init__(env)
        self._after_steps = after_steps
        self._episodes = frozenset(episodes)
        self._marker_dir = Path(marker_dir)
        self._episode_index = -1
        self._steps = 0

    def reset(self, **kwargs):
        self._episode_index += 1
        self._steps = 0
        return self.env.reset(**kwargs)

    def step(self, action):
        self._steps += 1
        if self._steps == self._after_steps and self._episode_index in self._episodes:
            if self._claim_marker(self._episode_index):
                raise InjectedFault(
                    f"injected fault in episode {self._episode_index} at step {self._steps}"
                )
        return self.env.step(action)

    def _claim_marker(self, episode_index: int) -> bool:
        """Create the marker of ``episode_index``; True only for the first env that does."""
        self._marker_dir.mkdir(parents=True, exist_ok=True)
        try:
            fd = os.open(self._marker_dir / f"episode_{episode_index}", os.O_CREAT | os.O_EXCL)
        except FileExistsError:
            return False
        os.close(fd)
        return True


def crashed_episodes(marker_dir: str | Path) -> list[int]:
    """Episode indices that have crashed so far (one marker file each)."""
    return sorted(int(p.name.split("_")[1]) for p in Path(marker_dir).glob("episode_*"))
