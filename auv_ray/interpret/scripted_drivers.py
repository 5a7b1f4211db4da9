"""Scripted drivers that make one trajectory of each class of thesis Table 3.3, and the recordings.

Each driver maps the env's last reward inputs (velocity, look-ahead direction, rangefinder
reading) and state to an action, like a human would with the keys of ``auv_ray.play``:

- ``follow``: line-of-sight course control toward the look-ahead point (a = [1, k·χ̃], with the
  course χ measured from the NED velocity; the controller that calibrates gym-auv's path following);
- ``backwards``: the same controller aimed at the opposite direction (the Otter cannot reverse);
- ``circle``: full thrust, full starboard turn;
- ``still``: thrust off;
- ``follow_then_ram``: ``follow`` for ``ram_after_steps`` steps, then steer at the nearest obstacle
  the rangefinder sees (progress, then a collision).

:func:`make_recordings` runs each driver on fixed seeds and writes the ``.npz`` files shipped in
``auv_ray/data/recordings`` (``scripts/make_recordings.py`` calls it).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import numpy as np

from auv_ray.envs.dynamics import wrap_angle
from auv_ray.interpret.env_probe import EnvProbe
from auv_ray.interpret.recording import EpisodeRecorder, EpisodeRecording

COURSE_GAIN = 3.0  # turn command per rad of course error
MIN_COURSE_SPEED_MPS = 0.2  # below this the course is taken from the heading

# (state [6], velocity NED [m/s] [2], look-ahead unit vector NED [2], rangefinder reading, step)
# -> action [2]
Driver = Callable[[np.ndarray, np.ndarray, np.ndarray, object, int], np.ndarray]


def _course_rad(state: np.ndarray, velocity_ned_mps: np.ndarray) -> float:
    if math.hypot(velocity_ned_mps[0], velocity_ned_mps[1]) < MIN_COURSE_SPEED_MPS:
        return float(state[2])
    return math.atan2(velocity_ned_mps[1], velocity_ned_mps[0])


def steer_to(course_rad: float, desired_rad: float) -> np.ndarray:
    return np.array(
        [1.0, np.clip(COURSE_GAIN * wrap_angle(desired_rad - course_rad), -1.0, 1.0)],
        dtype=np.float32,
    )


def follow(state, velocity_ned_mps, lookahead_unit_ned, reading, step) -> np.ndarray:
    desired = math.atan2(lookahead_unit_ned[1], lookahead_unit_ned[0])
    return steer_to(_course_rad(state, velocity_ned_mps), desired)


def backwards(state, velocity_ned_mps, lookahead_unit_ned, reading, step) -> np.ndarray:
    desired = math.atan2(lookahead_unit_ned[1], lookahead_unit_ned[0]) + math.pi
    return steer_to(_course_rad(state, velocity_ned_mps), desired)


def circle(state, velocity_ned_mps, lookahead_unit_ned, reading, step) -> np.ndarray:
    return np.array([1.0, 1.0], dtype=np.float32)


def still(state, velocity_ned_mps, lookahead_unit_ned, reading, step) -> np.ndarray:
    return np.array([-1.0, 0.0], dtype=np.float32)


def follow_then_ram(
    ram_after_steps: int, ray_angles_body_rad: np.ndarray, range_m: float
) -> Driver:
    def drive(state, velocity_ned_mps, lookahead_unit_ned, reading, step) -> np.ndarray:
        nearest = int(np.argmin(reading.distances_m))
        if step < ram_after_steps or reading.distances_m[nearest] >= range_m:
            return follow(state, velocity_ned_mps, lookahead_unit_ned, reading, step)
        return np.array(
            [1.0, np.clip(COURSE_GAIN * ray_angles_body_rad[nearest], -1.0, 1.0)], dtype=np.float32
        )

    return drive


def drive_episode(
    env, driver: Driver, seed: int, label: str, max_steps: int | None = None
) -> EpisodeRecording:
    """One recorded episode of ``driver`` on ``env`` reset with ``seed``."""
    probe = EnvProbe(env)
    _, info = env.reset(seed=seed)
    recorder = EpisodeRecorder(label=label, **probe.episode_header(seed))
    recorder.record_reset(info)
    velocity, lookahead, reading = probe.reward_inputs()
    terminated = truncated = False
    step = 0
    while not (terminated or truncated) and (max_steps is None or step < max_steps):
        action = driver(info["state"], velocity, lookahead, reading, step)
        _, reward, terminated, truncated, info = env.step(action)
        velocity, lookahead, reading = probe.reward_inputs()
        recorder.record_step(action, reward, info, velocity, lookahead, reading)
        step += 1
    return recorder.finish(terminated, truncated, meta={"driver": label})


# (file name, env id, driver name, seed): one or two trajectories per class of Table 3.3. Open
# water (PathFollowing) keeps the files small; the progress runs need obstacles to collide with.
SHIPPED_RECORDINGS = (
    ("backwards_pathfollowing_s0", "auv_ray/PathFollowing-v0", "backwards", 0),
    ("circle_pathfollowing_s0", "auv_ray/PathFollowing-v0", "circle", 0),
    ("still_pathfollowing_s0", "auv_ray/PathFollowing-v0", "still", 0),
    ("success_pathfollowing_s0", "auv_ray/PathFollowing-v0", "follow", 0),
    ("progress_collision_movingobstacles_s1", "auv_ray/MovingObstacles-v0", "follow", 1),
    ("progress_ram_movingobstacles_s1", "auv_ray/MovingObstacles-v0", "follow_then_ram", 1),
)
RAM_AFTER_STEPS = 150


def make_driver(name: str, env) -> Driver:
    """A driver by name (module docstring)."""
    simple = {"follow": follow, "backwards": backwards, "circle": circle, "still": still}
    if name in simple:
        return simple[name]
    if name == "follow_then_ram":
        finder = env.unwrapped.rangefinder
        return follow_then_ram(RAM_AFTER_STEPS, finder.ray_angles_body_rad, finder.range_m)
    raise ValueError(f"unknown driver {name!r}; allowed: {', '.join([*simple, 'follow_then_ram'])}")


def make_recordings(out_dir: str | Path, reward_preset: str | None = None) -> list[Path]:
    """Drive every entry of :data:`SHIPPED_RECORDINGS` and save it under ``out_dir``."""
    from auv_ray.experiments.environments import create_env

    config: dict = {"observation": {"image": False}}  # the reward does not depend on the image
    if reward_preset is not None:
        config["reward"] = {"preset": reward_preset}
    written = []
    for file_name, env_id, driver_name, seed in SHIPPED_RECORDINGS:
        env = create_env(env_id, config)
        recording = drive_episode(
            env, make_driver(driver_name, env), seed, f"scripted:{driver_name}"
        )
        written.append(recording.save(Path(out_dir) / f"{file_name}.npz"))
        env.close()
    return written
