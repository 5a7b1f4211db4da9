"""Scenario generators: one function per scenario, chosen by name from :data:`SCENARIOS`.

Each generator takes the env's generator and the ``scenario`` section of the env config and returns
a fresh :class:`Scenario` (the path, the own vessel's initial state and the obstacles); nothing is
kept between calls, so nothing accumulates across resets. The random scenarios follow gym-auv's
``MovingObstacles._generate``; the test scenarios follow gym-auv's ``testscenario.py`` with the
start heading set to the path direction (gym-auv's mirrored kinematics made most of them start
moving away from the path). The test scenarios ignore the config's random-scenario parameters.

Frames: NED plane, x north and y east [m]; headings from north toward east [rad].
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from auv_ray.envs.dynamics import WIDTH_M, wrap_angle
from auv_ray.envs.obstacles import CircleObstacles, MovingVessels, random_circles, random_vessels
from auv_ray.envs.path import Path, random_waypoints_through_origin

TEST_VESSEL_WIDTH_M = 30.0  # width of the single vessel in HeadOn / Crossing / Crossing1 [m]
TEST_VESSEL_SPEED_MPS = 0.5  # its speed [m/s]


@dataclass(frozen=True)
class Scenario:
    """What one episode starts from."""

    path: Path
    initial_state: np.ndarray  # [6] x [m], y [m], psi [rad], u [m/s], v [m/s], r [rad/s]
    circles: CircleObstacles
    vessels: MovingVessels


ScenarioGenerator = Callable[[np.random.Generator, Mapping[str, Any]], Scenario]


def _state_at(position_m: np.ndarray, heading_rad: float) -> np.ndarray:
    return np.array([position_m[0], position_m[1], heading_rad, 0.0, 0.0, 0.0])


def _random_start(rng: np.random.Generator, path: Path, params: Mapping[str, Any]) -> np.ndarray:
    """Path start + U(-a, a) per axis, heading = path direction + U(-pi, pi) (gym-auv)."""
    offset = params["start_offset_m"]
    position = path.start_m + rng.uniform(-offset, offset, size=2)
    heading = path.direction(0.0) + rng.uniform(-math.pi, math.pi)
    return _state_at(position, wrap_angle(heading))


def moving_obstacles(rng: np.random.Generator, params: Mapping[str, Any]) -> Scenario:
    """The thesis training task: a random path, 17 moving vessels and 11 static circles."""
    path = Path(random_waypoints_through_origin(rng, params["path_radius_m"]))
    state = _random_start(rng, path, params)
    position = state[:2]
    vessels = random_vessels(
        rng,
        path,
        position,
        params["n_moving_obstacles"],
        params["vessel_width_mean_m"],
        params["vessel_lateral_std_m"],
        params["vessel_speed_min_mps"],
        params["vessel_speed_max_mps"],
        WIDTH_M,
    )
    circles = random_circles(
        rng,
        path,
        position,
        params["n_static_obstacles"],
        params["static_radius_mean_m"],
        params["static_lateral_std_m"],
        WIDTH_M,
    )
    return Scenario(path, state, circles, vessels)


def path_following(rng: np.random.Generator, params: Mapping[str, Any]) -> Scenario:
    """A random path without obstacles."""
    path = Path(random_waypoints_through_origin(rng, params["path_radius_m"]))
    return Scenario(
        path, _random_start(rng, path, params), CircleObstacles.empty(), MovingVessels.empty()
    )


@functools.cache
def _straight_path(end_x_m: float, end_y_m: float) -> Path:
    return Path(np.array([[0.0, 0.0], [end_x_m, end_y_m]]))


@functools.cache
def _winding_path() -> Path:
    t = np.arange(500.0)
    return Path(np.stack([t * np.cos(t / 100.0), 2.0 * t], axis=1))


def _start_on_path(path: Path) -> np.ndarray:
    return _state_at(path.start_m, path.direction(0.0))


def growing_circles(rng: np.random.Generator, params: Mapping[str, Any]) -> Scenario:
    """TestScenario1: straight diagonal path, 20 circles of growing radius 10 + 10 o^1.5 on it."""
    path = _straight_path(1100.0, 1100.0)
    radii = 10.0 + 10.0 * np.arange(20.0) ** 1.5
    s = 30.0
    arclengths = []
    for radius in radii:
        s += 2.0 * radius + 30.0
        arclengths.append(s)
    circles = CircleObstacles(path.positions(np.array(arclengths)), radii)
    return Scenario(path, _start_on_path(path), circles, MovingVessels.empty())


def narrowing_corridor(rng: np.random.Generator, params: Mapping[str, Any]) -> Scenario:
    """TestScenario2: winding path in a narrowing corridor of radius-5 circles, a pair per 10 m."""
    path = _winding_path()
    s = np.arange(40.0, path.length_m, 10.0)
    half_width = 140.0 - 120.0 / (1.0 + np.exp(-0.005 * s))
    side = np.array([path.direction(si) for si in s]) - 0.5 * math.pi
    normal = np.stack([np.cos(side), np.sin(side)], axis=1)
    centre = path.positions(s)
    centers = np.concatenate(
        [centre + half_width[:, None] * normal, centre - half_width[:, None] * normal]
    )
    circles = CircleObstacles(centers, np.full(len(centers), 5.0))
    return Scenario(path, _start_on_path(path), circles, MovingVessels.empty())


def _ring(angles_rad: np.ndarray) -> CircleObstacles:
    centers = 100.0 * np.stack([np.cos(angles_rad), np.sin(angles_rad)], axis=1)
    return CircleObstacles(centers, np.full(len(angles_rad), 25.0))


def wall_arc(rng: np.random.Generator, params: Mapping[str, Any]) -> Scenario:
    """TestScenario3: 21 circles of radius 25 on a 90 degree arc 100 m ahead, across the path."""
    path = _straight_path(0.0, 500.0)
    circles = _ring(math.pi / 4.0 + np.arange(21) / 20.0 * math.pi / 2.0)
    return Scenario(path, _start_on_path(path), circles, MovingVessels.empty())


def broken_ring(rng: np.random.Generator, params: Mapping[str, Any]) -> Scenario:
    """TestScenario4: radius-25 circles on a ring 100 m around the start, every 18 deg, 0 to 252.

    gym-auv meant to leave one gap, but its condition drops every angle from 270 degrees on; this
    keeps the 15 circles that gym-auv's evaluations actually used.
    """
    path = _straight_path(0.0, 500.0)
    angles = np.arange(20) / 20.0 * 2.0 * math.pi
    circles = _ring(angles[angles < 1.5 * math.pi])
    return Scenario(path, _start_on_path(path), circles, MovingVessels.empty())


def _single_vessel(position_m: np.ndarray, velocity_mps: np.ndarray) -> MovingVessels:
    return MovingVessels.create(
        position_m[None], velocity_mps[None], np.array([TEST_VESSEL_WIDTH_M])
    )


def _bearing_unit(angle_rad: float) -> np.ndarray:
    """gym-auv's (sin a, cos a) direction: angle a measured from the path direction (+y)."""
    return np.array([math.sin(angle_rad), math.cos(angle_rad)])


def head_on(rng: np.random.Generator, params: Mapping[str, Any]) -> Scenario:
    """A vessel 150 m ahead, a few degrees off the path, coming straight at the start."""
    path = _straight_path(0.0, 250.0)
    angle = rng.uniform(-math.radians(5.0), math.radians(5.0))
    direction = _bearing_unit(angle)
    vessels = _single_vessel(path.start_m + 150.0 * direction, -TEST_VESSEL_SPEED_MPS * direction)
    return Scenario(path, _start_on_path(path), CircleObstacles.empty(), vessels)


def crossing(rng: np.random.Generator, params: Mapping[str, Any]) -> Scenario:
    """A vessel 200 m away at -45 degrees crossing the path at right angles."""
    path = _straight_path(0.0, 500.0)
    vessels = _single_vessel(
        path.start_m + 200.0 * _bearing_unit(math.radians(-45.0)),
        TEST_VESSEL_SPEED_MPS * _bearing_unit(math.radians(90.0)),
    )
    return Scenario(path, _start_on_path(path), CircleObstacles.empty(), vessels)


def crossing_1(rng: np.random.Generator, params: Mapping[str, Any]) -> Scenario:
    """A vessel 200 m away at 70 degrees crossing the path obliquely (heading -50 degrees)."""
    path = _straight_path(0.0, 500.0)
    vessels = _single_vessel(
        path.start_m + 200.0 * _bearing_unit(math.radians(70.0)),
        TEST_VESSEL_SPEED_MPS * _bearing_unit(math.radians(-50.0)),
    )
    return Scenario(path, _start_on_path(path), CircleObstacles.empty(), vessels)


SCENARIOS: dict[str, ScenarioGenerator] = {
    "moving_obstacles": moving_obstacles,
    "path_following": path_following,
    "test_scenario_1": growing_circles,
    "test_scenario_2": narrowing_corridor,
    "test_scenario_3": wall_arc,
    "test_scenario_4": broken_ring,
    "head_on": head_on,
    "crossing": crossing,
    "crossing_1": crossing_1,
}


def generate_scenario(name: str, rng: np.random.Generator, params: Mapping[str, Any]) -> Scenario:
    """A fresh scenario ``name`` drawn from ``rng``.

    Raises:
        KeyError: if ``name`` is not in :data:`SCENARIOS` (the message lists the names).
    """
    if name not in SCENARIOS:
        raise KeyError(f"unknown scenario {name!r}; choose one of {sorted(SCENARIOS)}")
    return SCENARIOS[name](rng, params)
