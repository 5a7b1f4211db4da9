"""Episode replay for DreamerV2: stores whole episodes, samples ``[B, L]`` windows.

Rows are stored in the official DreamerV2 alignment, one row per observation::

    env:        o_0 --a_0--> o_1 --a_1--> o_2 ... --a_{n-1}--> o_n (terminated or truncated)
    row t:      obs_t,  prev_action a_{t-1} (zeros at t=0),  reward r_{t-1} (0 at t=0)
    is_first:   1 at t=0                            (and at every window start / junction)
    is_terminated: 1 only at t=n when the episode terminated (truncation is never terminal)

RLlib's ``SingleAgentEpisode`` stores the action taken *at* ``o_t`` and the reward that
follows it, so each chunk is shifted by one step when it is added. Chunks of an ongoing
episode (same ``id_``, consecutive ``t_started``) are appended to the same stored episode.

Sampling picks each window's start uniformly over all stored rows; when a window runs past
the end of its episode it continues at the first stored row of a randomly drawn episode
(uniform over stored rows, so long episodes are not over-represented), with ``is_first`` set
at the junction. Episodes shorter than ``L`` are therefore kept and used. Capacity is counted
in rows; the oldest rows are evicted first (whole episodes, or the front of the oldest one),
at a cost proportional to the number of evicted episodes.
"""

from __future__ import annotations

import collections
import copy
from collections.abc import Iterable

import gymnasium as gym
import numpy as np
import numpy.typing as npt

_INITIAL_ROWS = 64


class _GrowingArray:
    """A numpy array with amortised O(1) appends along axis 0."""

    def __init__(self, item_shape: tuple[int, ...], dtype: npt.DTypeLike):
        self.data = np.zeros((_INITIAL_ROWS, *item_shape), dtype=dtype)
        self.size = 0

    def extend(self, rows: np.ndarray) -> None:
        needed = self.size + len(rows)
        if needed > len(self.data):
            new_rows = max(needed, 2 * len(self.data))
            grown = np.zeros((new_rows, *self.data.shape[1:]), dtype=self.data.dtype)
            grown[: self.size] = self.data[: self.size]
            self.data = grown
        self.data[self.size : needed] = rows
        self.size = needed

    def view(self) -> np.ndarray:
        return self.data[: self.size]


class _StoredEpisode:
    """One episode (or the stored tail of one) in DreamerV2 row alignment."""

    def __init__(self, obs_specs: dict, action_dim: int):
        self.obs = {k: _GrowingArray(shape, dtype) for k, (shape, dtype) in obs_specs.items()}
        self.prev_actions = _GrowingArray((action_dim,), np.float32)
        self.rewards = _GrowingArray((), np.float32)
        self.start = 0  # first row still stored (rows before it were evicted)
        self.terminated = False
        self.done = False
        self.next_t = 0  # env step index of the next chunk's first action

    def __len__(self) -> int:
        return self.rewards.size - self.start


class DreamerReplayBuffer:
    """FIFO replay of episodes with uniform ``[B, L]`` window sampling.

    Args:
        observation_space: A ``Box`` or a ``Dict`` of ``Box`` spaces (one array per key).
        action_space: ``Box`` (actions stored as agent-facing values in [-1, 1]) or
            ``Discrete`` (stored one-hot).
        capacity: Maximum number of stored rows (environment steps plus resets).
        seed: Seed of the sampling generator.
    """

    def __init__(
        self,
        observation_space: gym.Space,
        action_space: gym.Space,
        capacity: int,
        seed: int | None = None,
    ):
        if capacity < 1:
            raise ValueError(f"replay capacity must be >= 1, got {capacity}")
        self.observation_space = observation_space
        self.action_space = action_space
        self.capacity = int(capacity)
        self._obs_is_dict = isinstance(observation_space, gym.spaces.Dict)
        spaces = (
            dict(observation_space.spaces)
            if isinstance(observation_space, gym.spaces.Dict)
            else {"": observation_space}
        )
        # Boxes (check_spaces): Space.shape is None only for spaces without a fixed shape
        self._obs_specs = {k: (tuple(s.shape), s.dtype) for k, s in spaces.items()}  # type: ignore[arg-type]
        if isinstance(action_space, gym.spaces.Discrete):
            self._is_discrete = True
            self.action_dim = int(action_space.n)
        elif isinstance(action_space, gym.spaces.Box):
            self._is_discrete = False
            self.action_dim = int(np.prod(action_space.shape))
            self._action_low = np.asarray(action_space.low, np.float64).reshape(-1)
            self._action_high = np.asarray(action_space.high, np.float64).reshape(-1)
        else:
            raise ValueError(
                f"replay supports Box or Discrete action spaces, got {type(action_space).__name__}"
            )
        self._rng = np.random.default_rng(seed)
        self._episodes: collections.deque[_StoredEpisode] = collections.deque()
        self._open: dict[str, _StoredEpisode] = {}
        self._num_rows = 0
        self._num_added_env_steps = 0
        self._num_evicted_rows = 0

    # ------------------------------------------------------------------ adding
    def add(self, episodes: Iterable, actions_in_env_space: bool = False) -> int:
        """Adds ``SingleAgentEpisode`` chunks; returns the number of env steps added.

        ``actions_in_env_space=True`` marks Box actions given in the env's bounds (RLlib's
        random-action sampling); they are rescaled to [-1, 1] like the module's actions.
        """
        added = 0
        for episode in episodes:
            added += self._add_chunk(episode, actions_in_env_space)
        self._evict()
        return added

    def _add_chunk(self, episode, actions_in_env_space: bool) -> int:
        observations = episode.get_observations()
        obs = (
            {k: np.asarray(v) for k, v in observations.items()}
            if self._obs_is_dict
            else {"": np.asarray(observations)}
        )
        actions = self._actions_to_rows(np.asarray(episode.get_actions()), actions_in_env_space)
        rewards = np.asarray(episode.get_rewards(), dtype=np.float32).reshape(-1)
        num_steps = len(rewards)
        stored = self._open.get(episode.id_)
        if stored is not None and stored.next_t == episode.t_started:
            obs = {k: v[1:] for k, v in obs.items()}  # first obs repeats the previous chunk's last
            row_prev_actions, row_rewards = actions, rewards
        else:
            stored = _StoredEpisode(self._obs_specs, self.action_dim)
            stored.next_t = episode.t_started
            self._episodes.append(stored)
            row_prev_actions = np.concatenate([np.zeros((1, self.action_dim), np.float32), actions])
            row_rewards = np.concatenate([np.zeros(1, np.float32), rewards])
        for key, values in obs.items():
            stored.obs[key].extend(values)
        stored.prev_actions.extend(row_prev_actions)
        stored.rewards.extend(row_rewards)
        self._num_rows += len(row_rewards)
        stored.next_t += num_steps
        if episode.is_done:
            stored.done = True
            stored.terminated = bool(episode.is_terminated)
            self._open.pop(episode.id_, None)
        else:
            self._open[episode.id_] = stored
        self._num_added_env_steps += num_steps
        return num_steps

    def _actions_to_rows(self, actions: np.ndarray, in_env_space: bool) -> np.ndarray:
        if self._is_discrete:
            one_hot = np.zeros((len(actions), self.action_dim), np.float32)
            one_hot[np.arange(len(actions)), actions.astype(np.int64).reshape(-1)] = 1.0
            return one_hot
        actions = actions.reshape(len(actions), self.action_dim).astype(np.float64)
        if in_env_space:
            actions = (
                2.0 * (actions - self._action_low) / (self._action_high - self._action_low) - 1.0
            )
        return np.clip(actions, -1.0, 1.0).astype(np.float32)

    def _evict(self) -> None:
        while self._num_rows > self.capacity:
            oldest = self._episodes[0]
            excess = self._num_rows - self.capacity
            if len(oldest) <= excess:
                self._episodes.popleft()
                self._num_rows -= len(oldest)
                self._num_evicted_rows += len(oldest)
                for episode_id, stored in list(self._open.items()):
                    if stored is oldest:
                        del self._open[episode_id]
            else:
                oldest.start += excess
                self._num_rows -= excess
                self._num_evicted_rows += excess

    # ---------------------------------------------------------------- sampling
    def sample(self, batch_size_B: int, batch_length_L: int) -> dict:
        """Returns a dict of ``[B, L, ...]`` numpy arrays in the DreamerV2 alignment.

        Keys: ``obs`` (array, or dict of arrays for Dict spaces, in the space dtypes),
        ``prev_actions`` [B, L, A] float32, ``rewards`` [B, L] float32, ``is_first`` and
        ``is_terminated`` [B, L] float32.
        """
        if self._num_rows == 0:
            raise ValueError("cannot sample from an empty replay buffer")
        B, L = int(batch_size_B), int(batch_length_L)
        lengths = np.fromiter((len(e) for e in self._episodes), np.int64, len(self._episodes))
        ends = np.cumsum(lengths)
        obs = {k: np.zeros((B, L, *shape), dtype) for k, (shape, dtype) in self._obs_specs.items()}
        prev_actions_B_L = np.zeros((B, L, self.action_dim), np.float32)
        rewards_B_L = np.zeros((B, L), np.float32)
        is_first_B_L = np.zeros((B, L), np.float32)
        is_terminated_B_L = np.zeros((B, L), np.float32)
        for b in range(B):
            flat = int(self._rng.integers(self._num_rows))
            filled = 0
            while filled < L:
                index = int(np.searchsorted(ends, flat, side="right"))
                episode = self._episodes[index]
                offset = flat - (int(ends[index]) - len(episode))
                row = episode.start + offset
                take = min(L - filled, len(episode) - offset)
                window = slice(filled, filled + take)
                rows = slice(row, row + take)
                for key in obs:
                    obs[key][b, window] = episode.obs[key].data[rows]
                prev_actions_B_L[b, window] = episode.prev_actions.data[rows]
                rewards_B_L[b, window] = episode.rewards.data[rows]
                is_first_B_L[b, filled] = 1.0
                if episode.terminated and row + take == episode.rewards.size:
                    is_terminated_B_L[b, filled + take - 1] = 1.0
                filled += take
                # Continue at the first stored row of an episode drawn by its size.
                next_index = int(
                    np.searchsorted(ends, self._rng.integers(self._num_rows), side="right")
                )
                flat = int(ends[next_index] - lengths[next_index])
        # A window start row is always a fresh start: its previous action and reward belong to
        # the unseen past, so they are zeroed like at an episode start (official ``obs_step``).
        prev_actions_B_L[is_first_B_L > 0] = 0.0
        rewards_B_L[is_first_B_L > 0] = 0.0
        batch_obs = obs if self._obs_is_dict else obs[""]
        return {
            "obs": batch_obs,
            "prev_actions": prev_actions_B_L,
            "rewards": rewards_B_L,
            "is_first": is_first_B_L,
            "is_terminated": is_terminated_B_L,
        }

    # ----------------------------------------------------------------- metrics
    def get_num_timesteps(self) -> int:
        """Number of stored rows."""
        return self._num_rows

    def get_num_episodes(self) -> int:
        return len(self._episodes)

    def get_num_bytes(self) -> int:
        """Bytes the stored episodes' arrays hold now (allocated, so growth slack included)."""
        return sum(
            e.prev_actions.data.nbytes
            + e.rewards.data.nbytes
            + sum(a.data.nbytes for a in e.obs.values())
            for e in self._episodes
        )

    def get_added_timesteps(self) -> int:
        """Env steps added over the buffer's lifetime (evicted ones included)."""
        return self._num_added_env_steps

    def get_metrics(self) -> dict:
        return {
            "num_rows": self._num_rows,
            "num_episodes": len(self._episodes),
            "num_env_steps_added_lifetime": self._num_added_env_steps,
            "num_rows_evicted_lifetime": self._num_evicted_rows,
        }

    # ------------------------------------------------------------- checkpoint
    def get_state(self) -> dict:
        """A picklable snapshot: stored rows, open-episode map and the RNG state."""
        episodes = []
        index_of = {id(e): i for i, e in enumerate(self._episodes)}
        for e in self._episodes:
            rows = slice(e.start, e.rewards.size)
            episodes.append(
                {
                    "obs": {k: a.data[rows].copy() for k, a in e.obs.items()},
                    "prev_actions": e.prev_actions.data[rows].copy(),
                    "rewards": e.rewards.data[rows].copy(),
                    "trimmed": e.start > 0,
                    "terminated": e.terminated,
                    "done": e.done,
                    "next_t": e.next_t,
                }
            )
        return {
            "capacity": self.capacity,
            "episodes": episodes,
            "open": {eid: index_of[id(e)] for eid, e in self._open.items()},
            "num_added_env_steps": self._num_added_env_steps,
            "num_evicted_rows": self._num_evicted_rows,
            "rng": copy.deepcopy(self._rng.bit_generator.state),
        }

    def set_state(self, state: dict) -> None:
        self.capacity = int(state["capacity"])
        self._episodes = collections.deque()
        self._num_rows = 0
        for item in state["episodes"]:
            stored = _StoredEpisode(self._obs_specs, self.action_dim)
            for key, values in item["obs"].items():
                stored.obs[key].extend(values)
            stored.prev_actions.extend(item["prev_actions"])
            stored.rewards.extend(item["rewards"])
            stored.terminated = item["terminated"]
            stored.done = item["done"]
            stored.next_t = item["next_t"]
            self._episodes.append(stored)
            self._num_rows += len(stored)
        self._open = {eid: self._episodes[i] for eid, i in state["open"].items()}
        self._num_added_env_steps = int(state["num_added_env_steps"])
        self._num_evicted_rows = int(state["num_evicted_rows"])
        self._rng.bit_generator.state = copy.deepcopy(state["rng"])
