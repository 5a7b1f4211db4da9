"""Path: arclength parameterisation, random paths through the origin, projection, CTE sign."""

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.interpolate import PchipInterpolator

from auv_ray.envs.path import Path, random_waypoints_through_origin

SEEDS = range(8)


def _random_path(seed):
    return Path(random_waypoints_through_origin(np.random.default_rng(seed)))


@pytest.mark.parametrize("seed", SEEDS)
def test_random_path_runs_through_origin_from_400_m(seed):
    waypoints = random_waypoints_through_origin(np.random.default_rng(seed))
    assert len(waypoints) in (5, 7)
    assert np.linalg.norm(waypoints[0]) == pytest.approx(400.0)
    np.testing.assert_allclose(waypoints[-1], -waypoints[0])
    path = Path(waypoints)
    np.testing.assert_allclose(path.start_m, waypoints[0], atol=1e-9)
    np.testing.assert_allclose(path.end_m, waypoints[-1], atol=1e-9)
    assert (
        np.min(np.linalg.norm(path.points_m, axis=1)) < 1.0
    )  # passes (within a sample) the origin


def test_both_waypoint_counts_occur():
    counts = {len(random_waypoints_through_origin(np.random.default_rng(s))) for s in range(40)}
    assert counts == {5, 7}


@pytest.mark.parametrize("seed", SEEDS)
def test_points_are_spaced_uniformly_in_arclength(seed):
    path = _random_path(seed)
    segment_lengths = np.linalg.norm(np.diff(path.points_m, axis=0), axis=1)
    # chords of equal arcs: never longer than the arc, shorter only where the path bends
    # sharply (PCHIP's near-cusps at some waypoints), so nearly all equal the spacing
    assert np.all(segment_lengths <= path.spacing_m * (1.0 + 1e-5))
    assert np.mean(np.abs(segment_lengths - path.spacing_m) < 1e-4 * path.spacing_m) > 0.98
    assert segment_lengths.sum() == pytest.approx(path.length_m, rel=2e-3)
    np.testing.assert_allclose(np.diff(path.arclengths_m), path.spacing_m)
    assert path.arclengths_m[-1] == pytest.approx(path.length_m)


def test_length_equals_the_arclength_integral_of_the_pchip_curve():
    waypoints = random_waypoints_through_origin(np.random.default_rng(5))
    chord_t = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(waypoints, axis=0), axis=1))])
    derivative = PchipInterpolator(chord_t, waypoints, axis=0).derivative()
    integral = sum(
        quad(lambda t: np.linalg.norm(derivative(t)), a, b, limit=200)[0]
        for a, b in zip(chord_t[:-1], chord_t[1:], strict=True)
    )
    assert Path(waypoints).length_m == pytest.approx(integral, rel=1e-5)


def test_straight_path_geometry():
    path = Path(np.array([[0.0, 0.0], [1100.0, 1100.0]]))
    assert path.length_m == pytest.approx(1100.0 * math.sqrt(2.0))
    assert path.direction(100.0) == pytest.approx(math.pi / 4)
    np.testing.assert_allclose(path.position(100.0), [100.0 / math.sqrt(2.0)] * 2)
    # beyond the end the path continues along its end tangent
    np.testing.assert_allclose(
        path.position(path.length_m + 10.0), path.end_m + 10.0 / math.sqrt(2.0)
    )


def _brute_force_nearest(path, point):
    """Nearest of 2 cm samples and every polyline vertex (where the distance can have a kink)."""
    s_fine = np.concatenate(
        [np.linspace(0.0, path.length_m, int(path.length_m / 0.02) + 1), path.arclengths_m]
    )
    distances = np.linalg.norm(path.positions(s_fine) - point, axis=1)
    best = int(np.argmin(distances))
    return s_fine[best], distances[best]


@pytest.mark.parametrize("seed", range(4))
def test_projection_matches_brute_force_nearest_point(seed):
    path = _random_path(seed)
    rng = np.random.default_rng(100 + seed)
    for point in rng.uniform(-500.0, 500.0, size=(25, 2)):
        s_bar = path.project(point)
        s_brute, d_brute = _brute_force_nearest(path, point)
        d_bar = np.linalg.norm(path.position(s_bar) - point)
        assert d_bar <= d_brute + 1e-9  # never worse than any sample
        assert d_bar == pytest.approx(d_brute, abs=1e-3)
        if abs(s_bar - s_brute) > 0.05:  # only an exact tie between two branches may differ
            assert d_bar == pytest.approx(d_brute, abs=1e-6)


def test_projection_of_points_on_the_path_returns_their_arclength():
    path = _random_path(1)
    for s in np.linspace(0.0, path.length_m, 37):
        assert path.project(path.position(s)) == pytest.approx(s, abs=1e-6)


def test_cross_track_error_sign_follows_eq_3_6():
    # path heading north (+x): east (+y) is starboard, so a point east of it has y_e > 0
    path = Path(np.array([[0.0, 0.0], [500.0, 0.0]]))
    east = np.array([100.0, 20.0])
    assert path.cross_track_error(east, path.project(east)) == pytest.approx(20.0)
    west = np.array([100.0, -35.0])
    assert path.cross_track_error(west, path.project(west)) == pytest.approx(-35.0)
    # path heading east (+y): starboard is south (-x)
    path = Path(np.array([[0.0, 0.0], [0.0, 500.0]]))
    south = np.array([-12.0, 200.0])
    assert path.cross_track_error(south, path.project(south)) == pytest.approx(12.0)


@pytest.mark.parametrize("seed", SEEDS)
def test_progress_is_monotone_when_following(seed):
    """A pure-pursuit follower at 1.3 m/s toward the look-ahead point never loses progress."""
    path = _random_path(seed)
    position = path.start_m + np.array([10.0, -10.0])
    s_bar = [path.project(position)]
    while np.linalg.norm(path.end_m - position) > 5.0:
        target = path.position(min(path.length_m, s_bar[-1] + 150.0))
        step = target - position
        position = position + 1.3 * step / np.linalg.norm(step)
        s_bar.append(path.project(position))
        assert len(s_bar) < 3000
    assert np.all(np.diff(s_bar) >= 0.0)
    assert s_bar[-1] / path.length_m > 0.99


def test_progress_is_monotone_along_a_smooth_path_with_lateral_offsets():
    t = np.arange(500.0)
    path = Path(np.stack([t * np.cos(t / 100.0), 2.0 * t], axis=1))
    s = np.linspace(0.0, path.length_m, 400)
    sides = np.array([path.direction(si) + math.pi / 2 for si in s])
    lateral = 5.0 * np.sin(s / 40.0)
    points = path.positions(s) + lateral[:, None] * np.stack([np.cos(sides), np.sin(sides)], axis=1)
    s_bar = np.array([path.project(p) for p in points])
    assert np.all(np.diff(s_bar) > 0.0)
    np.testing.assert_allclose(s_bar, s, atol=0.05)


def test_invalid_waypoints_are_rejected():
    with pytest.raises(ValueError, match="waypoints_m"):
        Path(np.zeros((1, 2)))
    with pytest.raises(ValueError, match="distinct"):
        Path(np.zeros((3, 2)))
    with pytest.raises(ValueError, match="finite"):
        Path(np.array([[0.0, 0.0], [np.nan, 1.0]]))


def test_corners_are_the_interior_waypoints_where_the_path_turns():
    corner = Path(np.array([[0.0, 0.0], [400.0, 0.0], [400.0, 400.0]]))
    np.testing.assert_allclose(corner.corner_arclengths(), [400.0], atol=1.0)
    straight = Path(np.array([[0.0, 0.0], [200.0, 0.0], [400.0, 0.0]]))
    assert straight.corner_arclengths().size == 0
    gentle = Path(np.array([[0.0, 0.0], [400.0, 0.0], [800.0, 100.0]]))  # at most a 14° bend
    assert gentle.corner_arclengths().size == 0
    assert corner.corner_arclengths(min_turn_rad=math.radians(91.0)).size == 0
