"""Obstacles: static circles and moving vessels on straight tracks, and gym-auv's placement rule.

Every random draw comes from the generator passed in (the env's ``np_random``), so a seed fixes the
whole scenario. Moving vessels keep a constant velocity; their positions are computed analytically
from the elapsed time, p(t) = p0 + v t, instead of gym-auv's precomputed 10,000-point tracks.

A moving vessel's hull is gym-auv's pentagon of width (beam) w and length 2w, bow along +x:
``(-w/2, -w/2), (-w/2, w/2), (w/2, w/2), (3w/2, 0), (w/2, -w/2)``. Here it is rotated about the
vessel *position* (the origin of that pentagon), so the position is a fixed point of the hull for
every heading. gym-auv rotated it about the polygon centroid, which shifted the drawn and sensed
hull by 5w/18 along world +x whatever the heading.

Frames: NED plane, x north and y east [m]; headings from north toward east [rad]; body frame x
forward, y starboard.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from auv_ray.envs.path import Path


@dataclass(frozen=True)
class CircleObstacles:
    """Static circular obstacles."""

    centers_m: np.ndarray  # [N, 2] NED [m]
    radii_m: np.ndarray  # [N] [m]

    @staticmethod
    def empty() -> CircleObstacles:
        return CircleObstacles(np.zeros((0, 2)), np.zeros(0))

    def __len__(self) -> int:
        return len(self.radii_m)


@dataclass(frozen=True)
class MovingVessels:
    """Vessels moving at constant velocity; their hulls point along their velocity."""

    start_positions_m: np.ndarray  # [M, 2] positions at t = 0, NED [m]
    velocities_mps: np.ndarray  # [M, 2] NED [m/s]
    widths_m: np.ndarray  # [M] beam w; the hull is 2w long [m]
    hulls_relative_m: np.ndarray  # [M, 5, 2] hull vertices relative to the position, NED [m]

    @staticmethod
    def create(
        start_positions_m: np.ndarray, velocities_mps: np.ndarray, widths_m: np.ndarray
    ) -> MovingVessels:
        """Vessels with hulls rotated to their direction of motion (heading 0 when at rest)."""
        start = np.asarray(start_positions_m, dtype=np.float64).reshape(-1, 2)
        velocity = np.asarray(velocities_mps, dtype=np.float64).reshape(-1, 2)
        widths = np.asarray(widths_m, dtype=np.float64).reshape(-1)
        headings = np.arctan2(velocity[:, 1], velocity[:, 0])
        hulls = rotate_points(pentagon_hull_body_m(widths), headings)
        return MovingVessels(start, velocity, widths, hulls)

    @staticmethod
    def empty() -> MovingVessels:
        return MovingVessels.create(np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0))

    def __len__(self) -> int:
        return len(self.widths_m)

    def positions_at(self, time_s: float) -> np.ndarray:
        """[M, 2] positions after ``time_s`` seconds [m]."""
        return self.start_positions_m + time_s * self.velocities_mps

    def hulls_at(self, time_s: float) -> np.ndarray:
        """[M, 5, 2] hull polygons in the world frame after ``time_s`` seconds [m]."""
        return self.hulls_relative_m + self.positions_at(time_s)[:, None, :]


def pentagon_hull_body_m(widths_m: np.ndarray) -> np.ndarray:
    """[M, 5, 2] gym-auv's vessel pentagon in the body frame for each width w [m]."""
    w = np.asarray(widths_m, dtype=np.float64)[:, None]
    unit = np.array([[-0.5, -0.5], [-0.5, 0.5], [0.5, 0.5], [1.5, 0.0], [0.5, -0.5]])
    return w[:, :, None] * unit[None, :, :]


def rotate_points(points_M_K_2: np.ndarray, headings_rad: np.ndarray) -> np.ndarray:
    """[M, K, 2] body-frame points rotated by each heading into NED (about the body origin)."""
    cos = np.cos(headings_rad)[:, None]
    sin = np.sin(headings_rad)[:, None]
    x, y = points_M_K_2[..., 0], points_M_K_2[..., 1]
    return np.stack([cos * x - sin * y, sin * x + cos * y], axis=-1)


def body_to_world(points_K_2: np.ndarray, position_m: np.ndarray, heading_rad: float) -> np.ndarray:
    """[K, 2] body-frame points placed at a position and heading, NED [m]."""
    c, s = math.cos(heading_rad), math.sin(heading_rad)
    x, y = points_K_2[:, 0], points_K_2[:, 1]
    return np.stack([c * x - s * y + position_m[0], s * x + c * y + position_m[1]], axis=-1)


def place_along_path(
    rng: np.random.Generator,
    path: Path,
    own_position_m: np.ndarray,
    radius_m: float,
    lateral_std_m: float,
    clearance_m: float,
    max_tries: int = 10_000,
) -> np.ndarray:
    """gym-auv's ``generate_obstacle`` position rule, with the env's generator.

    s ~ U(0.1, 0.9) L; position = p(s) + delta (cos(chi_p - pi/2), sin(chi_p - pi/2)) with
    delta ~ N(0, lateral_std). Redrawn while within ``clearance_m + radius_m`` of the own vessel or
    within ``radius_m`` of the path end.
    """
    for _ in range(max_tries):
        s = rng.uniform(0.1, 0.9) * path.length_m
        delta = rng.normal(0.0, lateral_std_m)
        side = path.direction(s) - 0.5 * math.pi
        position = path.position(s) + delta * np.array([math.cos(side), math.sin(side)])
        if (
            np.linalg.norm(position - own_position_m) >= clearance_m + radius_m
            and np.linalg.norm(position - path.end_m) >= radius_m
        ):
            return position
    raise RuntimeError(
        f"could not place an obstacle of radius {radius_m} m clear of the vessel "
        f"in {max_tries} tries"
    )


def random_circles(
    rng: np.random.Generator,
    path: Path,
    own_position_m: np.ndarray,
    count: int,
    radius_mean_m: float,
    lateral_std_m: float,
    clearance_m: float,
) -> CircleObstacles:
    """``count`` circles of radius max(1, Poisson(radius_mean)) placed along the path."""
    centers = np.zeros((count, 2))
    radii = np.zeros(count)
    for i in range(count):
        radii[i] = max(1.0, float(rng.poisson(radius_mean_m)))
        centers[i] = place_along_path(
            rng, path, own_position_m, radii[i], lateral_std_m, clearance_m
        )
    return CircleObstacles(centers, radii)


def random_vessels(
    rng: np.random.Generator,
    path: Path,
    own_position_m: np.ndarray,
    count: int,
    width_mean_m: float,
    lateral_std_m: float,
    speed_min_mps: float,
    speed_max_mps: float,
    clearance_m: float,
) -> MovingVessels:
    """``count`` vessels of width max(1, Poisson(width_mean)) on straight tracks.

    Spawned along the path like the circles, with a direction ~ U(0, 2 pi) and a speed
    ~ U(speed_min, speed_max).
    """
    positions = np.zeros((count, 2))
    velocities = np.zeros((count, 2))
    widths = np.zeros(count)
    for i in range(count):
        widths[i] = max(1.0, float(rng.poisson(width_mean_m)))
        positions[i] = place_along_path(
            rng, path, own_position_m, widths[i], lateral_std_m, clearance_m
        )
        direction = rng.uniform(0.0, 2.0 * math.pi)
        speed = rng.uniform(speed_min_mps, speed_max_mps)
        velocities[i] = speed * np.array([math.cos(direction), math.sin(direction)])
    return MovingVessels.create(positions, velocities, widths)
