"""Scenarios: geometry of gym-auv's test scenarios, corrected start headings, seeded randomness."""

import math

import numpy as np
import pytest

from auv_ray.envs import scenarios
from auv_ray.envs.config import default_config

PARAMS = default_config()["scenario"]


def _make(name, seed=0, params=PARAMS):
    return scenarios.generate_scenario(name, np.random.default_rng(seed), params)


@pytest.mark.parametrize("name", sorted(scenarios.SCENARIOS))
def test_every_scenario_starts_at_rest_with_a_wrapped_heading(name):
    scenario = _make(name)
    state = scenario.initial_state
    assert state.shape == (6,)
    np.testing.assert_array_equal(state[3:], 0.0)
    assert -math.pi <= state[2] < math.pi


@pytest.mark.parametrize(
    "name",
    [
        "test_scenario_1",
        "test_scenario_2",
        "test_scenario_3",
        "test_scenario_4",
        "head_on",
        "crossing",
        "crossing_1",
    ],
)
def test_test_scenarios_start_on_the_path_heading_along_it(name):
    scenario = _make(name)
    np.testing.assert_allclose(scenario.initial_state[:2], scenario.path.start_m)
    assert scenario.initial_state[2] == pytest.approx(scenario.path.direction(0.0))


def test_moving_obstacles_counts_and_start():
    scenario = _make("moving_obstacles", seed=3)
    assert len(scenario.vessels) == 17
    assert len(scenario.circles) == 11
    offset = scenario.initial_state[:2] - scenario.path.start_m
    assert np.all(np.abs(offset) <= 25.0)
    assert np.linalg.norm(scenario.path.start_m) == pytest.approx(400.0)


def test_counts_come_from_the_config():
    params = dict(PARAMS, n_moving_obstacles=3, n_static_obstacles=0)
    scenario = _make("moving_obstacles", params=params)
    assert (len(scenario.vessels), len(scenario.circles)) == (3, 0)


def test_path_following_has_no_obstacles():
    scenario = _make("path_following")
    assert len(scenario.vessels) == 0 and len(scenario.circles) == 0


def test_random_start_heading_covers_all_directions():
    headings = [_make("path_following", seed=s).initial_state[2] for s in range(40)]
    relative = [
        (h - _make("path_following", seed=s).path.direction(0.0) + math.pi) % (2 * math.pi)
        - math.pi
        for s, h in enumerate(headings)
    ]
    assert min(relative) < -2.0 and max(relative) > 2.0


def test_same_seed_same_scenario_different_seed_different():
    a, b, c = (
        _make("moving_obstacles", 11),
        _make("moving_obstacles", 11),
        _make("moving_obstacles", 12),
    )
    np.testing.assert_array_equal(a.path.points_m, b.path.points_m)
    np.testing.assert_array_equal(a.circles.centers_m, b.circles.centers_m)
    np.testing.assert_array_equal(a.vessels.velocities_mps, b.vessels.velocities_mps)
    np.testing.assert_array_equal(a.initial_state, b.initial_state)
    assert not np.array_equal(a.circles.centers_m, c.circles.centers_m)


def test_scenario_1_growing_circles_on_the_diagonal():
    scenario = _make("test_scenario_1")
    assert scenario.path.length_m == pytest.approx(1555.6, abs=0.1)
    assert scenario.initial_state[2] == pytest.approx(math.pi / 4)  # gym-auv: -pi/4
    radii = scenario.circles.radii_m
    np.testing.assert_allclose(radii[:4], [10.0, 20.0, 38.284, 61.962], atol=1e-3)
    centers = scenario.circles.centers_m
    np.testing.assert_allclose(centers[:, 0], centers[:, 1])  # on the diagonal
    # s += 2 r + 30 before each circle, starting from s = 30
    arclength = np.linalg.norm(centers, axis=1)
    np.testing.assert_allclose(np.diff(arclength), 2.0 * radii[1:] + 30.0)
    assert arclength[0] == pytest.approx(30.0 + 2.0 * 10.0 + 30.0)


def test_scenario_2_narrowing_corridor():
    scenario = _make("test_scenario_2")
    assert scenario.path.length_m == pytest.approx(1427.9, abs=0.1)
    np.testing.assert_allclose(scenario.path.end_m, [136.8, 998.0], atol=0.1)
    assert scenario.initial_state[2] == pytest.approx(1.107, abs=1e-3)
    assert len(scenario.circles) == 278
    np.testing.assert_array_equal(scenario.circles.radii_m, 5.0)
    first = scenario.circles.centers_m[0]
    assert scenario.path.project(first) == pytest.approx(40.0, abs=0.5)
    distances = [
        np.linalg.norm(c - scenario.path.position(scenario.path.project(c)))
        for c in scenario.circles.centers_m[[0, 138]]
    ]
    assert distances[0] == pytest.approx(140.0 - 120.0 / (1.0 + math.exp(-0.2)), abs=0.1)
    assert distances[1] < distances[0] - 30.0  # the corridor narrows


def test_scenario_3_wall_arc_across_the_path():
    scenario = _make("test_scenario_3")
    centers = scenario.circles.centers_m
    assert len(centers) == 21
    np.testing.assert_allclose(np.linalg.norm(centers, axis=1), 100.0)
    angles = np.arctan2(centers[:, 1], centers[:, 0])
    assert angles.min() == pytest.approx(math.pi / 4) and angles.max() == pytest.approx(
        3 * math.pi / 4
    )
    np.testing.assert_array_equal(scenario.circles.radii_m, 25.0)


def test_scenario_4_ring_keeps_gym_auvs_15_circles():
    scenario = _make("test_scenario_4")
    angles = (
        np.degrees(np.arctan2(scenario.circles.centers_m[:, 1], scenario.circles.centers_m[:, 0]))
        % 360
    )
    np.testing.assert_allclose(np.sort(angles), np.arange(15) * 18.0, atol=1e-9)


def test_head_on_vessel_comes_straight_at_the_start():
    angles = []
    for seed in range(20):
        scenario = _make("head_on", seed)
        position = scenario.vessels.start_positions_m[0]
        velocity = scenario.vessels.velocities_mps[0]
        assert np.linalg.norm(position) == pytest.approx(150.0)
        assert np.linalg.norm(velocity) == pytest.approx(0.5)
        np.testing.assert_allclose(velocity / 0.5, -position / 150.0)
        assert scenario.vessels.widths_m[0] == 30.0
        angles.append(math.degrees(math.atan2(position[0], position[1])))
    assert max(np.abs(angles)) <= 5.0 and len(set(np.round(angles, 6))) == 20
    np.testing.assert_array_equal(
        _make("head_on", 4).vessels.start_positions_m, _make("head_on", 4).vessels.start_positions_m
    )


def test_crossing_vessels():
    crossing = _make("crossing")
    np.testing.assert_allclose(
        crossing.vessels.start_positions_m[0], [-141.421, 141.421], atol=1e-3
    )
    np.testing.assert_allclose(crossing.vessels.velocities_mps[0], [0.5, 0.0], atol=1e-12)
    crossing_1 = _make("crossing_1")
    np.testing.assert_allclose(
        crossing_1.vessels.start_positions_m[0], [187.939, 68.404], atol=1e-3
    )
    np.testing.assert_allclose(crossing_1.vessels.velocities_mps[0], [-0.383, 0.321], atol=1e-3)


def test_unknown_scenario_lists_the_names():
    with pytest.raises(KeyError, match="moving_obstacles"):
        _make("nope")
