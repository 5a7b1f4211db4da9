"""Navigation quantities (eqs. 3.2-3.7) and the scaled dense features."""

import math

import numpy as np
import pytest

from auv_ray.envs import navigation
from auv_ray.envs.path import Path

NORTH_PATH = Path(np.array([[0.0, 0.0], [500.0, 0.0]]))


def test_quantities_on_a_straight_path():
    nav = navigation.navigate(NORTH_PATH, np.array([100.0, 20.0]), 0.0, 150.0)
    assert nav.s_bar_m == pytest.approx(100.0)
    assert nav.progress == pytest.approx(0.2)
    assert nav.cross_track_error_m == pytest.approx(20.0)
    assert nav.heading_error_rad == pytest.approx(math.atan2(-20.0, 150.0))
    assert nav.lookahead_heading_error_rad == pytest.approx(0.0)
    np.testing.assert_allclose(
        nav.lookahead_unit_ned, np.array([150.0, -20.0]) / math.hypot(150.0, 20.0)
    )
    assert nav.goal_distance_m == pytest.approx(math.hypot(400.0, 20.0))


def test_errors_are_wrapped_to_minus_pi_pi():
    nav = navigation.navigate(NORTH_PATH, np.array([100.0, 0.0]), math.pi - 0.1, 150.0)
    assert nav.lookahead_heading_error_rad == pytest.approx(-(math.pi - 0.1))
    nav = navigation.navigate(NORTH_PATH, np.array([100.0, 0.0]), -math.pi + 0.1, 150.0)
    assert nav.heading_error_rad == pytest.approx(math.pi - 0.1)


def test_lookahead_stops_at_the_path_end():
    nav = navigation.navigate(NORTH_PATH, np.array([450.0, 10.0]), 0.0, 150.0)
    np.testing.assert_allclose(
        nav.lookahead_unit_ned, np.array([50.0, -10.0]) / math.hypot(50.0, 10.0)
    )
    at_end = navigation.navigate(NORTH_PATH, np.array([500.0, 0.0]), 0.3, 150.0)
    np.testing.assert_allclose(at_end.lookahead_unit_ned, [1.0, 0.0])
    assert at_end.progress == 1.0 and at_end.heading_error_rad == pytest.approx(-0.3)


def test_progress_is_clipped_before_the_start():
    nav = navigation.navigate(NORTH_PATH, np.array([-30.0, 5.0]), 0.0, 150.0)
    assert nav.progress == 0.0


def test_dense_features_are_scaled_and_clipped():
    nav = navigation.navigate(NORTH_PATH, np.array([250.0, -75.0]), 0.5, 150.0)
    state = np.array([250.0, -75.0, 0.5, 1.289, -0.074, 0.0866])
    features = navigation.dense_features(nav, state)
    assert features.dtype == np.float32 and features.shape == (navigation.N_DENSE,)
    expected = [
        1.289 / 2.0,
        -0.074 / 0.5,
        0.0866 / 0.2,
        -75.0 / 150.0,
        nav.heading_error_rad / math.pi,
        -0.5 / math.pi,
        0.5,
    ]
    np.testing.assert_allclose(features, expected, rtol=1e-6)
    far = navigation.navigate(NORTH_PATH, np.array([250.0, 400.0]), 0.0, 150.0)
    assert navigation.dense_features(far, np.array([250.0, 400.0, 0.0, 5.0, 0.0, 0.0]))[
        [0, 3]
    ].tolist() == [1.0, 1.0]


def test_full_speed_turning_does_not_saturate():
    state = np.array([0.0, 0.0, 0.0, 1.29, -0.075, 0.1])  # the largest values the Otter reaches
    nav = navigation.navigate(NORTH_PATH, state[:2], 0.0, 150.0)
    assert np.all(np.abs(navigation.dense_features(nav, state)[:3]) < 0.7)


# A 90° corner: 400 m north, then 400 m east (PCHIP keeps both legs straight).
CORNER_PATH = Path(np.array([[0.0, 0.0], [400.0, 0.0], [400.0, 400.0]]))


@pytest.mark.parametrize(
    "position, heading", [((100.0, 20.0), 0.0), ((250.0, -35.0), 0.4), ((30.0, 5.0), -1.0)]
)
def test_both_lookahead_modes_agree_exactly_on_a_straight_path(position, heading):
    along = navigation.navigate(NORTH_PATH, np.array(position), heading, 150.0, "path")
    tangent = navigation.navigate(NORTH_PATH, np.array(position), heading, 150.0, "tangent")
    for field in along.__dataclass_fields__:
        np.testing.assert_array_equal(getattr(along, field), getattr(tangent, field), err_msg=field)


@pytest.mark.parametrize("before_corner_m", [20.0, 50.0, 100.0])
def test_before_a_90_degree_corner_the_modes_differ_by_the_expected_angle(before_corner_m):
    # On the first leg, d metres before the corner: the path point lies Delta - d along the
    # second leg, so it bears atan2(Delta - d, d) from the vessel; the tangent point dead ahead.
    position = np.array([400.0 - before_corner_m, 0.0])
    along = navigation.navigate(CORNER_PATH, position, 0.0, 150.0, "path")
    tangent = navigation.navigate(CORNER_PATH, position, 0.0, 150.0, "tangent")
    expected = math.atan2(150.0 - before_corner_m, before_corner_m)
    assert along.heading_error_rad - tangent.heading_error_rad == pytest.approx(expected, abs=1e-3)
    assert tangent.heading_error_rad == pytest.approx(0.0, abs=1e-6)
    assert along.lookahead_heading_error_rad == pytest.approx(math.pi / 2, abs=1e-3)
    assert tangent.lookahead_heading_error_rad == pytest.approx(0.0, abs=1e-6)
    # the same quantities that do not depend on the look-ahead point
    assert along.cross_track_error_m == tangent.cross_track_error_m
    assert along.progress == tangent.progress


def test_the_tangent_point_is_fossens_line_of_sight_bearing():
    # off a straight leg by y_e, the bearing is chi_p - atan(y_e / Delta) (Fossen's LOS law)
    position = np.array([200.0, 30.0])  # 30 m to starboard of the northbound first leg
    nav = navigation.navigate(CORNER_PATH, position, 0.2, 150.0, "tangent")
    assert nav.heading_error_rad == pytest.approx(-math.atan(30.0 / 150.0) - 0.2)


def test_an_unknown_lookahead_mode_is_refused():
    with pytest.raises(ValueError, match="look-ahead mode must be one of"):
        navigation.navigate(NORTH_PATH, np.array([0.0, 0.0]), 0.0, 150.0, "sideways")


def test_the_tangent_mode_reaches_the_features_and_the_path_reward_of_the_env():
    import gymnasium as gym

    import auv_ray.envs  # noqa: F401  (registers the ids)

    envs = {
        mode: gym.make("auv_ray/PathFollowing-v0", config={"lookahead_mode": mode}).unwrapped
        for mode in navigation.LOOKAHEAD_MODES
    }
    rewards, headings = {}, {}
    for mode, env in envs.items():
        env.reset(seed=11)
        for _ in range(120):  # hard to port: the vessel leaves the path, into its bends
            obs, reward, *_, info = env.step(np.array([1.0, -0.6], dtype=np.float32))
        terms = info["reward_terms"]
        assert sum(terms.values()) == pytest.approx(reward, rel=1e-9, abs=1e-12)
        rewards[mode], headings[mode] = terms["path"], env.navigation.heading_error_rad
        s_bar = env.navigation.s_bar_m
        point, _ = navigation.lookahead_point(env.scenario.path, s_bar, 150.0, mode)
        to_point = point - env.scene.position_m
        np.testing.assert_allclose(
            env.navigation.lookahead_unit_ned, to_point / np.linalg.norm(to_point), atol=1e-12
        )
    assert headings["path"] != headings["tangent"] and rewards["path"] != rewards["tangent"]
    with pytest.raises(ValueError, match="lookahead_mode"):
        gym.make("auv_ray/PathFollowing-v0", config={"lookahead_mode": "sideways"})


def test_the_cross_track_error_near_corners_is_averaged_apart():
    from auv_ray.envs.episode_metrics import NEAR_CORNER_M, EpisodeTally

    tally = EpisodeTally()
    for cte_m, corner_m in ((2.0, 500.0), (10.0, NEAR_CORNER_M), (-20.0, 3.0), (4.0, math.inf)):
        tally.add_step({"cross_track_error": cte_m, "corner_distance": corner_m})
    outcome = EpisodeTally.from_state(tally.to_state()).outcome()
    assert outcome.mean_cross_track_error_m == pytest.approx(9.0)
    assert outcome.mean_cross_track_error_near_corners_m == pytest.approx(15.0)
    far = EpisodeTally()
    far.add_step({"cross_track_error": 1.0, "corner_distance": 500.0})
    assert math.isnan(far.outcome().mean_cross_track_error_near_corners_m)


def test_the_env_reports_the_arclength_to_the_nearest_corner():
    import gymnasium as gym

    import auv_ray.envs  # noqa: F401  (registers the ids)

    env = gym.make("auv_ray/PathFollowing-v0").unwrapped
    _, info = env.reset(seed=4)
    corners = env.scenario.path.corner_arclengths()
    assert corners.size >= 1  # a random 5- or 7-waypoint path bends somewhere
    for _ in range(30):
        _, _, _, _, info = env.step(np.array([1.0, 0.0], dtype=np.float32))
        expected = np.abs(corners - env.navigation.s_bar_m).min()
        assert info["corner_distance"] == pytest.approx(expected)
