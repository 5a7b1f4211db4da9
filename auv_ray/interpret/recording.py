"""Recorded episodes: everything needed to replay the reward without re-simulating.

One episode is one ``.npz`` file (numpy arrays plus a JSON ``meta`` string), loadable without a
window or the environment. Per step it holds the full vessel state, the action, the reward and its
terms as the environment computed them, and exactly the inputs of
``auv_ray.envs.reward.los_colav_reward``: the NED velocity, the unit vector to the look-ahead point,
the rangefinder reading (distances, radial and lateral obstacle speeds, hit indices) and the
collision / goal flags. On disk the inputs are float32, the rewards float64. Time alignment: row
``t`` of the per-step arrays is the transition ``state_t --action_t--> state_{t+1}``; ``states``,
``progress``, ``goal_distance_m`` and ``cross_track_error_m`` have one more row (row 0 is the state
after ``reset``).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

FORMAT_VERSION = 1

_STEP_ARRAYS = (
    "actions",
    "rewards",
    "reward_terms",
    "velocity_ned_mps",
    "lookahead_unit_ned",
    "distances_m",
    "radial_speed_mps",
    "lateral_speed_mps",
    "hit_index",
    "collision",
    "reached_goal",
)
_STATE_ARRAYS = ("states", "progress", "goal_distance_m", "cross_track_error_m")
_STATIC_ARRAYS = ("ray_angles_body_rad", "path_points_m")
# Inputs stored as float32 on disk (they are most of a file's size); rewards recomputed from a saved
# file therefore match the recorded (float64) rewards within ~1e-6, and exactly in memory.
_FLOAT32_ON_DISK = (
    "states",
    "progress",
    "goal_distance_m",
    "cross_track_error_m",
    "velocity_ned_mps",
    "lookahead_unit_ned",
    "distances_m",
    "radial_speed_mps",
    "lateral_speed_mps",
    "path_points_m",
)


@dataclass
class EpisodeRecording:
    """One recorded episode (see the module docstring for the time alignment)."""

    env_id: str
    seed: int | None
    env_config: dict[str, Any]  # the env's resolved config (JSON-serialisable)
    reward_params: dict[str, float]  # the reward parameters the env used
    reward_term_names: list[str]
    states: np.ndarray  # [T+1, 6] x [m], y [m], psi [rad], u [m/s], v [m/s], r [rad/s]
    progress: np.ndarray  # [T+1] path progress s/L
    goal_distance_m: np.ndarray  # [T+1] distance to the path end [m]
    cross_track_error_m: np.ndarray  # [T+1] [m]
    actions: np.ndarray  # [T, 2] agent-facing actions in [-1, 1]
    rewards: np.ndarray  # [T] raw env rewards
    reward_terms: np.ndarray  # [T, K] per-term rewards, columns named by reward_term_names
    velocity_ned_mps: np.ndarray  # [T, 2] own velocity over ground, NED [m/s]
    lookahead_unit_ned: np.ndarray  # [T, 2] unit vector to the look-ahead point, NED
    distances_m: np.ndarray  # [T, R] rangefinder distances [m]
    radial_speed_mps: np.ndarray  # [T, R] hit obstacle speed toward the vessel [m/s]
    lateral_speed_mps: np.ndarray  # [T, R] [m/s]
    hit_index: np.ndarray  # [T, R] int, -1 where a ray hits nothing
    collision: np.ndarray  # [T] bool
    reached_goal: np.ndarray  # [T] bool
    ray_angles_body_rad: np.ndarray  # [R]
    path_points_m: np.ndarray  # [P, 2] the path polyline, NED [m]
    terminated: bool
    truncated: bool
    label: str = ""  # who or what drove it (e.g. "human", "scripted:circle")
    meta: dict[str, Any] = field(default_factory=dict)  # free-form extras

    @property
    def n_steps(self) -> int:
        return len(self.rewards)

    @property
    def episode_return(self) -> float:
        return float(np.sum(self.rewards))

    def save(self, path: str | Path) -> Path:
        """Write a compressed ``.npz``; returns the path written."""
        path = Path(path)
        if path.suffix != ".npz":
            raise ValueError(f"recording file must end in .npz, got {path}")
        path.parent.mkdir(parents=True, exist_ok=True)
        meta = {
            "format_version": FORMAT_VERSION,
            "env_id": self.env_id,
            "seed": self.seed,
            "env_config": self.env_config,
            "reward_params": self.reward_params,
            "reward_term_names": list(self.reward_term_names),
            "terminated": bool(self.terminated),
            "truncated": bool(self.truncated),
            "label": self.label,
            "meta": self.meta,
        }
        arrays = {
            name: getattr(self, name) for name in _STEP_ARRAYS + _STATE_ARRAYS + _STATIC_ARRAYS
        }
        arrays["hit_index"] = arrays["hit_index"].astype(np.int16)
        for name in _FLOAT32_ON_DISK:
            arrays[name] = arrays[name].astype(np.float32)
        np.savez_compressed(path, meta=np.array(json.dumps(meta)), **arrays)
        return path


def load_recording(path: str | Path) -> EpisodeRecording:
    """Read a recording written by :meth:`EpisodeRecording.save`, with a clear error otherwise."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"recording not found: {path}")
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {name: data[name] for name in data.files}
    except (ValueError, OSError) as error:
        raise ValueError(f"{path} is not a recording .npz file ({error})") from error
    missing = [
        n for n in ("meta",) + _STEP_ARRAYS + _STATE_ARRAYS + _STATIC_ARRAYS if n not in arrays
    ]
    if missing:
        raise ValueError(f"{path} is not an auv_ray recording: missing {', '.join(missing)}")
    meta = json.loads(str(arrays.pop("meta")))
    if meta.get("format_version") != FORMAT_VERSION:
        raise ValueError(
            f"{path} has recording format {meta.get('format_version')!r}; "
            f"this version reads {FORMAT_VERSION}"
        )
    arrays["collision"] = arrays["collision"].astype(bool)
    arrays["reached_goal"] = arrays["reached_goal"].astype(bool)
    arrays["hit_index"] = arrays["hit_index"].astype(np.int64)
    for name in _FLOAT32_ON_DISK:
        arrays[name] = arrays[name].astype(np.float64)
    return EpisodeRecording(
        env_id=meta["env_id"],
        seed=meta["seed"],
        env_config=meta["env_config"],
        reward_params=meta["reward_params"],
        reward_term_names=list(meta["reward_term_names"]),
        terminated=meta["terminated"],
        truncated=meta["truncated"],
        label=meta.get("label", ""),
        meta=meta.get("meta", {}),
        **arrays,
    )


class EpisodeRecorder:
    """Collects one episode step by step; :meth:`finish` returns the :class:`EpisodeRecording`."""

    def __init__(
        self,
        env_id: str,
        seed: int | None,
        env_config: dict[str, Any],
        reward_params: dict[str, float],
        ray_angles_body_rad: np.ndarray,
        path_points_m: np.ndarray,
        label: str = "",
    ):
        self._header: dict[str, Any] = {
            "env_id": env_id,
            "seed": seed,
            "env_config": env_config,
            "reward_params": dict(reward_params),
            "ray_angles_body_rad": np.asarray(ray_angles_body_rad, dtype=np.float64),
            "path_points_m": np.asarray(path_points_m, dtype=np.float64),
            "label": label,
        }
        self._rows: dict[str, list] = {name: [] for name in _STEP_ARRAYS + _STATE_ARRAYS}
        self._term_names: list[str] | None = None

    def record_reset(self, info: dict[str, Any]) -> None:
        """Row 0 of the state arrays, from the info returned by ``reset``."""
        if self._rows["states"]:
            raise RuntimeError("record_reset called twice for one episode")
        self._record_state(info)

    def record_step(
        self,
        action: np.ndarray,
        reward: float,
        info: dict[str, Any],
        velocity_ned_mps: np.ndarray,
        lookahead_unit_ned: np.ndarray,
        reading: Any,
    ) -> None:
        """One transition: the action taken, what the env returned, and the reward inputs."""
        if not self._rows["states"]:
            raise RuntimeError("record_reset must come before record_step")
        terms = info["reward_terms"]
        if self._term_names is None:
            self._term_names = list(terms)
        elif list(terms) != self._term_names:
            raise ValueError(
                f"reward terms changed within an episode: {list(terms)} vs {self._term_names}"
            )
        rows = self._rows
        rows["actions"].append(np.asarray(action, dtype=np.float32))
        rows["rewards"].append(float(reward))
        rows["reward_terms"].append([float(terms[name]) for name in self._term_names])
        rows["velocity_ned_mps"].append(np.asarray(velocity_ned_mps, dtype=np.float64))
        rows["lookahead_unit_ned"].append(np.asarray(lookahead_unit_ned, dtype=np.float64))
        rows["distances_m"].append(np.asarray(reading.distances_m, dtype=np.float64))
        rows["radial_speed_mps"].append(np.asarray(reading.radial_speed_mps, dtype=np.float64))
        rows["lateral_speed_mps"].append(np.asarray(reading.lateral_speed_mps, dtype=np.float64))
        rows["hit_index"].append(np.asarray(reading.hit_index, dtype=np.int64))
        rows["collision"].append(bool(info["collision"]))
        rows["reached_goal"].append(bool(info["reached_goal"]))
        self._record_state(info)

    def finish(
        self, terminated: bool, truncated: bool, meta: dict[str, Any] | None = None
    ) -> EpisodeRecording:
        """The finished episode (at least one step must have been recorded)."""
        if not self._rows["rewards"]:
            raise RuntimeError("an episode recording needs at least one step")
        arrays: dict[str, Any] = {name: np.asarray(values) for name, values in self._rows.items()}
        arrays["reward_terms"] = arrays["reward_terms"].reshape(len(arrays["rewards"]), -1)
        return EpisodeRecording(
            **self._header,
            **arrays,
            reward_term_names=list(self._term_names or []),
            terminated=bool(terminated),
            truncated=bool(truncated),
            meta=dict(meta or {}),
        )

    def _record_state(self, info: dict[str, Any]) -> None:
        self._rows["states"].append(np.asarray(info["state"], dtype=np.float64))
        self._rows["progress"].append(float(info["progress"]))
        self._rows["goal_distance_m"].append(float(info["goal_distance"]))
        self._rows["cross_track_error_m"].append(float(info["cross_track_error"]))
