"""Obstacles: hull geometry about the vessel position, analytic motion, seeded placement."""

import math

import numpy as np
import pytest

from auv_ray.envs import obstacles
from auv_ray.envs.path import Path, random_waypoints_through_origin


def _path(seed=0):
    return Path(random_waypoints_through_origin(np.random.default_rng(seed)))


def test_pentagon_is_2w_long_and_w_wide_with_the_bow_forward():
    hull = obstacles.pentagon_hull_body_m(np.array([10.0]))[0]
    assert hull[:, 0].max() - hull[:, 0].min() == pytest.approx(20.0)
    assert hull[:, 1].max() - hull[:, 1].min() == pytest.approx(10.0)
    np.testing.assert_allclose(hull[np.argmax(hull[:, 0])], [15.0, 0.0])


@pytest.mark.parametrize("heading", [0.0, 0.7, math.pi / 2, -2.5, math.pi])
def test_hull_rotates_about_the_vessel_position(heading):
    velocity = 2.0 * np.array([[math.cos(heading), math.sin(heading)]])
    vessels = obstacles.MovingVessels.create(np.array([[100.0, -50.0]]), velocity, np.array([8.0]))
    hull = vessels.hulls_at(0.0)[0]
    local = obstacles.pentagon_hull_body_m(np.array([8.0]))[0]
    # distances from the position to each vertex do not depend on the heading
    np.testing.assert_allclose(
        np.linalg.norm(hull - [100.0, -50.0], axis=1), np.linalg.norm(local, axis=1)
    )
    bow = hull[np.argmax(np.linalg.norm(hull - [100.0, -50.0], axis=1))]
    np.testing.assert_allclose(
        bow, [100.0 + 12.0 * math.cos(heading), -50.0 + 12.0 * math.sin(heading)]
    )


def test_starboard_of_an_east_heading_vessel_is_south():
    vessels = obstacles.MovingVessels.create(
        np.zeros((1, 2)), np.array([[0.0, 1.0]]), np.array([2.0])
    )
    hull = vessels.hulls_at(0.0)[0]
    local = obstacles.pentagon_hull_body_m(np.array([2.0]))[0]
    starboard_vertex = hull[np.argmax(local[:, 1] - local[:, 0])]  # (-w/2, +w/2): aft starboard
    assert starboard_vertex[0] < 0.0  # south
    assert starboard_vertex[1] < 0.0  # aft (west)


def test_positions_advance_analytically():
    start = np.array([[0.0, 0.0], [10.0, 5.0]])
    velocity = np.array([[1.0, 2.0], [-3.0, 0.5]])
    vessels = obstacles.MovingVessels.create(start, velocity, np.array([5.0, 7.0]))
    np.testing.assert_allclose(vessels.positions_at(1234.0), start + 1234.0 * velocity)
    np.testing.assert_allclose(
        vessels.hulls_at(7.0) - vessels.hulls_at(3.0),
        np.broadcast_to((4.0 * velocity)[:, None, :], (2, 5, 2)),
    )


def test_body_to_world_places_the_bow_ahead():
    points = np.array([[1.0, 0.0], [0.0, 1.0]])
    world = obstacles.body_to_world(points, np.array([5.0, 5.0]), math.pi / 2)
    np.testing.assert_allclose(world, [[5.0, 6.0], [4.0, 5.0]], atol=1e-12)


def test_placement_keeps_clear_of_vessel_and_goal():
    path = _path(1)
    rng = np.random.default_rng(0)
    own = path.start_m
    for _ in range(200):
        position = obstacles.place_along_path(rng, path, own, 30.0, 250.0, 1.255)
        assert np.linalg.norm(position - own) >= 31.255
        assert np.linalg.norm(position - path.end_m) >= 30.0


def test_placement_without_lateral_spread_lies_on_the_middle_of_the_path():
    path = _path(2)
    rng = np.random.default_rng(1)
    for _ in range(50):
        position = obstacles.place_along_path(rng, path, path.start_m, 5.0, 0.0, 1.255)
        s = path.project(position)
        assert np.linalg.norm(path.position(s) - position) < 1e-6
        assert 0.1 * path.length_m - 1e-6 <= s <= 0.9 * path.length_m + 1e-6


def test_placement_that_cannot_succeed_names_the_problem():
    path = Path(np.array([[0.0, 0.0], [100.0, 0.0]]))
    with pytest.raises(RuntimeError, match="could not place"):
        obstacles.place_along_path(
            np.random.default_rng(0), path, np.array([50.0, 0.0]), 500.0, 0.0, 1.0, max_tries=20
        )


def test_random_obstacles_follow_the_distributions():
    path = _path(3)
    rng = np.random.default_rng(4)
    circles = obstacles.random_circles(rng, path, path.start_m, 400, 30.0, 250.0, 1.255)
    assert len(circles) == 400
    assert circles.radii_m.min() >= 1.0
    assert circles.radii_m.mean() == pytest.approx(30.0, abs=1.5)
    vessels = obstacles.random_vessels(rng, path, path.start_m, 400, 10.0, 500.0, 1.0, 3.0, 1.255)
    speeds = np.linalg.norm(vessels.velocities_mps, axis=1)
    assert speeds.min() >= 1.0 and speeds.max() <= 3.0
    assert vessels.widths_m.mean() == pytest.approx(10.0, abs=1.0)
    headings = np.arctan2(vessels.velocities_mps[:, 1], vessels.velocities_mps[:, 0])
    assert np.histogram(headings, bins=4, range=(-math.pi, math.pi))[0].min() > 60


def test_same_generator_state_gives_identical_obstacles():
    path = _path(5)
    first = obstacles.random_vessels(
        np.random.default_rng(9), path, path.start_m, 17, 10.0, 500.0, 1.0, 3.0, 1.255
    )
    second = obstacles.random_vessels(
        np.random.default_rng(9), path, path.start_m, 17, 10.0, 500.0, 1.0, 3.0, 1.255
    )
    np.testing.assert_array_equal(first.hulls_at(5.0), second.hulls_at(5.0))
    third = obstacles.random_vessels(
        np.random.default_rng(10), path, path.start_m, 17, 10.0, 500.0, 1.0, 3.0, 1.255
    )
    assert not np.array_equal(first.start_positions_m, third.start_positions_m)
