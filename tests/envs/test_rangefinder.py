"""The rangefinder against brute-force oracles: exact circles, shapely polygons, speeds, overlap."""

from __future__ import annotations

import numpy as np
import pytest
from _scenes import make_scene, pentagon
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from shapely.geometry import Point, Polygon

from auv_ray.envs._rangefinder_oracle import oracle_measure
from auv_ray.envs.rangefinder import (
    COLLISION_DISTANCE_M,
    Rangefinder,
    RangefinderReading,
    hull_overlap,
)

N_RAYS = 64  # fewer rays than the env's 256 keep the brute-force oracle quick
RANGE_M = 150.0
TOL_M = 1e-6


def _tangent_distances(rf: Rangefinder, scene) -> np.ndarray:
    """[R, C + M K] along-ray distance where a ray grazes within 1e-9 m, else nan.

    Grazing means touching a circle or passing a hull vertex. There, whether the ray hits is
    decided by the last bit of the ray direction, so either the grazing point or the oracle's
    answer is accepted.
    """
    dirs = rf.ray_directions_ned(scene.heading_rad)
    rel = (
        np.concatenate((scene.circle_centers_m, scene.vessel_hulls_m.reshape(-1, 2)))
        - scene.position_m
    )
    radii = np.concatenate((scene.circle_radii_m, np.zeros(scene.vessel_hulls_m[..., 0].size)))
    t_ca = dirs @ rel.T
    perp = np.abs(dirs[:, :1] * rel[:, 1] - dirs[:, 1:] * rel[:, 0])
    tangent = (np.abs(perp - radii) <= 1e-9) & (t_ca > 0)
    return np.where(tangent, t_ca, np.nan)


def _assert_matches_oracle(rf: Rangefinder, scene) -> RangefinderReading:
    fast = rf.measure(scene)
    slow = oracle_measure(scene, rf.n_rays, rf.range_m, circles="analytic")
    tangent_R_C = _tangent_distances(rf, scene)
    fast_at_tangent = (np.abs(tangent_R_C - fast.distances_m[:, None]) <= TOL_M).any(axis=1)
    slow_at_tangent = (np.abs(tangent_R_C - slow.distances_m[:, None]) <= TOL_M).any(axis=1)
    grazing = np.isfinite(tangent_R_C).any(axis=1)
    agree = np.abs(fast.distances_m - slow.distances_m) <= TOL_M
    # at a tangency: we hit the tangent point, or we missed it where the oracle hit it
    tangent_ok = fast_at_tangent | (slow_at_tangent & (fast.distances_m >= slow.distances_m))
    assert np.all(agree | (grazing & tangent_ok))
    np.testing.assert_allclose(
        fast.distances_m[~grazing], slow.distances_m[~grazing], rtol=0, atol=TOL_M
    )
    same = fast.hit_index == slow.hit_index
    # a different obstacle may only be reported where two boundaries are hit at the same distance
    assert np.all(same | agree | grazing)
    assert np.all((fast.hit_index >= 0) == (fast.distances_m < rf.range_m))
    np.testing.assert_allclose(fast.radial_speed_mps[same], slow.radial_speed_mps[same], atol=1e-9)
    np.testing.assert_allclose(
        fast.lateral_speed_mps[same], slow.lateral_speed_mps[same], atol=1e-9
    )
    return fast


def test_ray_layout_matches_gym_auv():
    rf = Rangefinder()
    assert rf.ray_angles_body_rad.shape == (256,)
    assert rf.ray_angles_body_rad[127] == pytest.approx(0.0, abs=1e-12)
    assert rf.ray_angles_body_rad[255] == pytest.approx(np.pi)
    assert np.allclose(np.diff(rf.ray_angles_body_rad), 2 * np.pi / 256)


@pytest.mark.parametrize(
    "kwargs", [{"n_rays": 0}, {"n_rays": 2.5}, {"range_m": -1.0}, {"range_m": np.nan}]
)
def test_bad_construction_is_rejected(kwargs):
    with pytest.raises(ValueError, match="rangefinder"):
        Rangefinder(**kwargs)


def test_empty_scene_reads_full_range():
    reading = Rangefinder(N_RAYS).measure(make_scene())
    assert np.all(reading.distances_m == RANGE_M)
    assert np.all(reading.hit_index == -1)
    assert not reading.radial_speed_mps.any() and not reading.lateral_speed_mps.any()


def test_circle_dead_ahead_and_rotation_with_heading():
    rf = Rangefinder()
    # circle of radius 10 centred 40 m north; heading north: ray 127 reads 30 m
    north = rf.measure(make_scene(circles=[(40.0, 0.0, 10.0)], heading_rad=0.0))
    assert north.distances_m[127] == pytest.approx(30.0, abs=1e-9)
    assert north.hit_index[127] == 0
    # heading east: the same circle is now on the port beam, body angle -pi/2 (ray 63)
    east = rf.measure(make_scene(circles=[(40.0, 0.0, 10.0)], heading_rad=np.pi / 2))
    assert east.distances_m[63] == pytest.approx(30.0, abs=1e-9)
    assert east.distances_m[127] == RANGE_M


def test_reading_is_never_stale():
    rf = Rangefinder(N_RAYS)
    assert rf.measure(make_scene(circles=[(20.0, 0.0, 5.0)])).distances_m.min() < RANGE_M
    after = rf.measure(make_scene(circles=[(2000.0, 0.0, 5.0)]))
    assert np.all(after.distances_m == RANGE_M) and np.all(after.hit_index == -1)


def test_inside_circle_reads_zero_everywhere():
    reading = Rangefinder(N_RAYS).measure(make_scene(circles=[(3.0, 1.0, 10.0), (60.0, 0.0, 5.0)]))
    assert np.all(reading.distances_m == 0.0)
    assert np.all(reading.hit_index == 0)


def test_touching_circle_reads_zero_everywhere():
    scene = make_scene(circles=[(10.0, 0.0, 10.0)])
    reading = _assert_matches_oracle(Rangefinder(N_RAYS), scene)
    assert np.all(reading.distances_m == 0.0)


def test_inside_vessel_reads_zero_everywhere():
    hull = pentagon(20.0, (-5.0, 0.0), 0.3)
    reading = _assert_matches_oracle(
        Rangefinder(N_RAYS), make_scene(hulls=[hull], velocities=[(1.0, 0.0)])
    )
    assert np.all(reading.distances_m == 0.0)
    assert np.all(reading.hit_index == 0)


def test_grazing_circle_tangent_to_a_ray():
    rf = Rangefinder()
    d = np.array([np.cos(rf.ray_angles_body_rad[140]), np.sin(rf.ray_angles_body_rad[140])])
    normal = np.array([-d[1], d[0]])
    radius, along = 10.0, 60.0
    center = along * d + radius * normal
    tangent_hit = rf.measure(make_scene(circles=[(*center, radius * (1 + 1e-9))]))
    assert tangent_hit.distances_m[140] == pytest.approx(along, abs=1e-3)
    just_missed = rf.measure(make_scene(circles=[(*center, radius * (1 - 1e-9))]))
    assert just_missed.distances_m[140] == RANGE_M


def test_grazing_a_hull_vertex_and_edge_along_a_ray():
    rf = Rangefinder(N_RAYS)
    d = np.array([np.cos(rf.ray_angles_body_rad[40]), np.sin(rf.ray_angles_body_rad[40])])
    normal = np.array([-d[1], d[0]])
    # a vertex exactly on the ray, the hull otherwise on one side of it
    tip = 50.0 * d
    hull = np.array(
        [
            tip,
            tip + 10 * normal + 5 * d,
            tip + 20 * normal,
            tip + 10 * normal - 5 * d,
            tip + 2 * normal,
        ]
    )
    _assert_matches_oracle(rf, make_scene(hulls=[hull]))
    # an edge lying on the ray: the nearest point of that edge is reported
    box = np.array([30 * d, 45 * d, 45 * d + 8 * normal, 37 * d + 9 * normal, 30 * d + 8 * normal])
    reading = _assert_matches_oracle(rf, make_scene(hulls=[box]))
    assert reading.distances_m[40] == pytest.approx(30.0, abs=TOL_M)


def test_overlapping_obstacles_report_the_nearest_boundary():
    rf = Rangefinder()
    scene = make_scene(
        circles=[(40.0, 0.0, 10.0), (45.0, 5.0, 12.0), (-30.0, 0.0, 8.0)],
        hulls=[pentagon(10.0, (28.0, -2.0), 0.5), pentagon(8.0, (31.0, 0.0), 2.0)],
        velocities=[(1.0, 0.0), (0.0, -1.0)],
    )
    reading = _assert_matches_oracle(rf, scene)
    assert reading.distances_m[127] < 30.0  # the hulls poke out in front of the first circle
    assert reading.hit_index[127] >= 3  # a vessel, listed after the three circles


def test_head_on_vessel_reads_radial_speed_toward_the_sensor():
    rf = Rangefinder()
    hull = pentagon(10.0, (80.0, 0.0), np.pi)
    toward = rf.measure(make_scene(hulls=[hull], velocities=[(-2.0, 0.0)]))
    assert toward.radial_speed_mps[127] == pytest.approx(2.0)
    assert toward.lateral_speed_mps[127] == pytest.approx(0.0, abs=1e-12)
    away = rf.measure(make_scene(hulls=[hull], velocities=[(2.0, 0.0)]))
    assert away.radial_speed_mps[127] == pytest.approx(-2.0)
    crossing = rf.measure(make_scene(hulls=[hull], velocities=[(0.0, 1.5)]))
    assert crossing.radial_speed_mps[127] == pytest.approx(0.0, abs=1e-12)
    assert crossing.lateral_speed_mps[127] == pytest.approx(1.5)
    static = rf.measure(make_scene(circles=[(80.0, 0.0, 5.0)]))
    assert not static.radial_speed_mps.any()


def test_speed_is_absolute_not_relative_to_own_motion():
    hull = pentagon(10.0, (80.0, 0.0), np.pi)
    reading = Rangefinder().measure(
        make_scene(hulls=[hull], velocities=[(-2.0, 0.0)], velocity_ned_mps=(1.2, 0.0))
    )
    assert reading.radial_speed_mps[127] == pytest.approx(2.0)


# ----------------------------------------------------------------------------- property tests

coord = st.floats(-120.0, 120.0, allow_nan=False)


@st.composite
def scenes(draw):
    n_circles = draw(st.integers(0, 5))
    circles = [(draw(coord), draw(coord), draw(st.floats(0.5, 40.0))) for _ in range(n_circles)]
    n_vessels = draw(st.integers(0, 4))
    hulls, velocities = [], []
    for _ in range(n_vessels):
        center = np.array([draw(coord), draw(coord)])
        if draw(st.booleans()):
            hull = pentagon(draw(st.floats(1.0, 21.0)), center, draw(st.floats(-np.pi, np.pi)))
        else:  # a star-shaped, possibly non-convex simple polygon
            gaps = draw(st.lists(st.floats(0.4, 1.2), min_size=5, max_size=5))
            angles = draw(st.floats(-np.pi, np.pi)) + np.cumsum(gaps)
            radii = np.array(draw(st.lists(st.floats(1.0, 25.0), min_size=5, max_size=5)))
            hull = center + radii[:, None] * np.stack((np.cos(angles), np.sin(angles)), axis=1)
        hulls.append(hull)
        velocities.append((draw(st.floats(-3, 3)), draw(st.floats(-3, 3))))
    where = draw(st.sampled_from(["free", "on_circle", "in_hull"]))
    position = np.array([draw(st.floats(-30, 30)), draw(st.floats(-30, 30))])
    if where == "on_circle" and circles:
        x, y, r = circles[0]
        a = draw(st.floats(-np.pi, np.pi))
        position = np.array([x + r * np.cos(a), y + r * np.sin(a)])
    elif where == "in_hull" and hulls:
        position = hulls[0].mean(axis=0)
    heading = draw(st.floats(-np.pi, np.pi))
    return make_scene(
        position_m=position,
        heading_rad=heading,
        circles=circles,
        hulls=np.array(hulls) if hulls else None,
        velocities=velocities if hulls else None,
    )


@settings(max_examples=60, deadline=None)
@given(scenes())
def test_matches_brute_force_oracle(scene):
    _assert_matches_oracle(Rangefinder(N_RAYS), scene)


@settings(max_examples=40, deadline=None)
@given(scenes())
def test_hull_overlap_matches_shapely(scene):
    own = Polygon(scene.own_hull_m)
    expected = any(
        own.distance(Point(c)) <= r
        for c, r in zip(scene.circle_centers_m, scene.circle_radii_m, strict=True)
    ) or any(own.intersects(Polygon(h)) for h in scene.vessel_hulls_m)
    assert hull_overlap(scene) == expected


def test_hull_overlap_cases():
    assert not hull_overlap(make_scene(circles=[(5.0, 0.0, 3.0)]))
    assert hull_overlap(make_scene(circles=[(3.0, 0.0, 3.0)]))  # circle reaches the bow
    assert hull_overlap(make_scene(circles=[(0.0, 0.0, 0.1)]))  # tiny circle inside the hull
    assert hull_overlap(make_scene(hulls=[pentagon(1.0, (0.5, 0.2), 1.0)]))
    assert not hull_overlap(make_scene(hulls=[pentagon(1.0, (6.0, 0.0), 1.0)]))
    # a large vessel that swallows the own hull (no edges cross)
    assert hull_overlap(make_scene(hulls=[pentagon(30.0, (-10.0, 0.0), 0.0)]))


def test_collision_distance_is_the_own_vessel_width():
    assert COLLISION_DISTANCE_M == 1.255


@settings(max_examples=15, deadline=None)
@given(scenes())
def test_exact_circles_are_bracketed_by_shapely_buffers(scene):
    """Buffered circles (inscribed polygons) are hit no earlier, and at most a sagitta later."""
    gap_m = np.hypot(*(scene.circle_centers_m - scene.position_m).T) - scene.circle_radii_m
    assume(len(gap_m) > 0 and gap_m.min() > 1e-6)  # clearly outside: the bracket holds there
    circle_only = make_scene(
        position_m=scene.position_m,
        heading_rad=scene.heading_rad,
        circles=np.column_stack((scene.circle_centers_m, scene.circle_radii_m)),
    )
    quad_segs = 256
    exact = Rangefinder(N_RAYS).measure(circle_only)
    poly = oracle_measure(circle_only, N_RAYS, RANGE_M, circles="shapely", quad_segs=quad_segs)
    assert np.all(exact.distances_m <= poly.distances_m + TOL_M)
    sagitta_m = scene.circle_radii_m.max() * (1 - np.cos(np.pi / (4 * quad_segs)))
    # away from grazing incidence the polygon is hit within a few sagittas of the circle
    hit = (exact.hit_index >= 0) & (poly.hit_index == exact.hit_index) & (exact.distances_m > 0)
    dirs = Rangefinder(N_RAYS).ray_directions_ned(scene.heading_rad)
    for i in np.flatnonzero(hit):
        j = exact.hit_index[i]
        rel = scene.circle_centers_m[j] - scene.position_m
        miss = abs(dirs[i, 0] * rel[1] - dirs[i, 1] * rel[0])
        if miss < 0.7 * scene.circle_radii_m[j]:
            assert poly.distances_m[i] - exact.distances_m[i] <= 3 * sagitta_m + TOL_M
