"""Path-following quantities and the dense observation (thesis Table 3.1), scaled to [-1, 1].

``navigate`` computes, for the own vessel's position and heading, the nearest-point arclength s_bar
(eq. 3.2), the look-ahead point, the heading error toward it (eq. 3.3), the look-ahead heading error
against the path direction there (eq. 3.4), the signed cross-track error (eq. 3.6), the progress
alpha = s_bar / L (eq. 3.7) and the distance to the path end.

Two look-ahead points (``LOOKAHEAD_MODES``), both Delta metres ahead:

- ``"path"`` (the thesis, gym-auv): the path point p(min(L, s_bar + Delta)). In a bend it lies
  round the corner, so the bearing toward it points across the inside of the bend: the agent
  that follows it cuts corners (thesis §6.2).
- ``"tangent"`` (thesis §6.2's recommendation; Fossen's line-of-sight guidance for curved paths):
  the point p(s_bar) + Delta * (cos chi_p(s_bar), sin chi_p(s_bar)) on the path tangent at the
  nearest point, so the bearing toward it is chi_p(s_bar) - atan(y_e / Delta) and the path
  direction "there" is chi_p(s_bar). On a straight path the two points coincide.

``dense_features`` turns them into the 7 dense features, each divided by a documented scale so that
normal operation stays inside [-1, 1] (gym-auv clipped raw values, so surge saturated at 1 m/s and
the heading errors at 1 rad), and clipped to [-1, 1]:

    index  feature                            scale
    0      surge u                            2 m/s      (full-thrust steady state 1.29 m/s)
    1      sway v                             0.5 m/s    (|v| < 0.1 m/s in a full turn)
    2      yaw rate r                         0.2 rad/s  (full-turn steady state 0.087 rad/s)
    3      cross-track error y_e              150 m      (the look-ahead distance)
    4      heading error to look-ahead point  pi rad     (exact range)
    5      look-ahead heading error           pi rad     (exact range)
    6      progress alpha                     1          (already in [0, 1])
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from auv_ray.envs.dynamics import wrap_angle
from auv_ray.envs.path import Path

SURGE_SCALE_MPS = 2.0
SWAY_SCALE_MPS = 0.5
YAW_RATE_SCALE_RADPS = 0.2
CROSS_TRACK_SCALE_M = 150.0
ANGLE_SCALE_RAD = math.pi
DENSE_FEATURE_NAMES = (
    "surge",
    "sway",
    "yaw_rate",
    "cross_track_error",
    "heading_error",
    "lookahead_heading_error",
    "progress",
)
N_DENSE = len(DENSE_FEATURE_NAMES)
LOOKAHEAD_MODES = ("path", "tangent")


@dataclass(frozen=True)
class Navigation:
    """Where the vessel is relative to the path."""

    s_bar_m: float  # arclength of the nearest path point [m]
    progress: float  # s_bar / L in [0, 1]
    cross_track_error_m: float  # signed, positive to starboard of the path (eq. 3.6) [m]
    heading_error_rad: float  # bearing of the look-ahead point minus heading, wrapped [rad]
    lookahead_heading_error_rad: float  # path direction at the look-ahead point minus heading [rad]
    lookahead_unit_ned: np.ndarray  # [2] unit vector from the vessel to the look-ahead point
    goal_distance_m: float  # distance to the path end [m]


def lookahead_point(
    path: Path, s_bar_m: float, lookahead_m: float, mode: str = "path"
) -> tuple[np.ndarray, float]:
    """The look-ahead point [2] (NED [m]) and the path direction chi_p there [rad], for the
    nearest-point arclength ``s_bar_m`` (see the module docstring for the two modes)."""
    if mode == "path":
        s_lookahead = min(path.length_m, s_bar_m + lookahead_m)
        return path.position(s_lookahead), path.direction(s_lookahead)
    if mode == "tangent":
        chi_p = path.direction(s_bar_m)
        tangent = np.array([math.cos(chi_p), math.sin(chi_p)])
        return path.position(s_bar_m) + lookahead_m * tangent, chi_p
    raise ValueError(f"look-ahead mode must be one of {list(LOOKAHEAD_MODES)}, got {mode!r}")


def navigate(
    path: Path,
    position_m: np.ndarray,
    heading_rad: float,
    lookahead_m: float,
    lookahead_mode: str = "path",
) -> Navigation:
    """Path-following quantities for a vessel at ``position_m`` with heading ``heading_rad``."""
    s_bar = path.project(position_m)
    point_m, chi_lookahead = lookahead_point(path, s_bar, lookahead_m, lookahead_mode)
    to_lookahead = point_m - position_m
    distance = math.hypot(to_lookahead[0], to_lookahead[1])
    if distance > 1e-9:
        unit = to_lookahead / distance
        bearing = math.atan2(to_lookahead[1], to_lookahead[0])
    else:
        unit = np.array([math.cos(chi_lookahead), math.sin(chi_lookahead)])
        bearing = chi_lookahead
    end = path.end_m
    return Navigation(
        s_bar_m=s_bar,
        progress=min(1.0, max(0.0, s_bar / path.length_m)),
        cross_track_error_m=path.cross_track_error(position_m, s_bar),
        heading_error_rad=wrap_angle(bearing - heading_rad),
        lookahead_heading_error_rad=wrap_angle(chi_lookahead - heading_rad),
        lookahead_unit_ned=unit,
        goal_distance_m=math.hypot(end[0] - position_m[0], end[1] - position_m[1]),
    )


def dense_features(navigation: Navigation, state: np.ndarray) -> np.ndarray:
    """[7] float32 dense observation in [-1, 1]: u, v, r, y_e, heading errors, progress (scaled)."""
    features = np.array(
        [
            state[3] / SURGE_SCALE_MPS,
            state[4] / SWAY_SCALE_MPS,
            state[5] / YAW_RATE_SCALE_RADPS,
            navigation.cross_track_error_m / CROSS_TRACK_SCALE_M,
            navigation.heading_error_rad / ANGLE_SCALE_RAD,
            navigation.lookahead_heading_error_rad / ANGLE_SCALE_RAD,
            navigation.progress,
        ],
        dtype=np.float32,
    )
    return np.clip(features, -1.0, 1.0, out=features)
