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
