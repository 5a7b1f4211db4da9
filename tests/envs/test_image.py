"""The ego-centric image: exact colours, bow up, starboard right, rotation with the heading."""

from __future__ import annotations

import numpy as np
import pytest
from _scenes import make_scene, pentagon

from auv_ray.envs.image import (
    IMAGE_COLOURS,
    OWN_VESSEL_RGB,
    PATH_RGB,
    STATIC_OBSTACLE_RGB,
    TRAIL_RGB,
    VESSEL_OBSTACLE_RGB,
    WATER_RGB,
    EgoImageRenderer,
    polyline_runs_in_box,
    thin_polyline,
)


@pytest.fixture(scope="module")
def renderer():
    return EgoImageRenderer()


def _mask(image, rgb):
    return np.all(image == np.array(rgb, dtype=np.uint8), axis=2)


def _centroid(image, rgb):
    rows, cols = np.nonzero(_mask(image, rgb))
    assert rows.size, f"colour {rgb} not in the image"
    return rows.mean(), cols.mean()


def _busy_scene(heading_rad=0.3):
    path = np.stack((np.linspace(-400, 400, 801), 40 * np.sin(np.linspace(0, 6, 801))), axis=1)
    trail = np.stack((np.linspace(-120, 0, 121)[:-1], np.zeros(120)), axis=1)
    return make_scene(
        position_m=(0.0, 0.0),
        heading_rad=heading_rad,
        circles=[(60.0, -50.0, 20.0), (-90.0, 70.0, 35.0), (400.0, 0.0, 30.0)],
        hulls=[pentagon(10.0, (40.0, 60.0), 1.0), pentagon(6.0, (-60.0, -40.0), -2.0)],
        velocities=[(1.0, 0.0), (0.0, 2.0)],
        path_points_m=path,
        trail_m=trail,
    )


def test_shape_dtype_and_only_the_gym_auv_colours(renderer):
    image = renderer.render(_busy_scene())
    assert image.shape == (64, 64, 3) and image.dtype == np.uint8
    colours = {tuple(int(v) for v in rgb) for rgb in image.reshape(-1, 3)}
    assert colours == set(IMAGE_COLOURS)  # every element visible, nothing else (no anti-aliasing)


def test_exact_colour_values():
    assert WATER_RGB == (160, 205, 255) and PATH_RGB == (130, 170, 140)
    assert TRAIL_RGB == (0, 115, 115) and STATIC_OBSTACLE_RGB == (240, 240, 240)
    assert VESSEL_OBSTACLE_RGB == (255, 0, 0) and OWN_VESSEL_RGB == (250, 155, 40)


def test_own_vessel_at_the_centre(renderer):
    row, col = _centroid(renderer.render(make_scene(heading_rad=1.0)), OWN_VESSEL_RGB)
    assert abs(row - 32) <= 1 and abs(col - 32) <= 1


@pytest.mark.parametrize("heading_rad", [0.0, 0.7, -2.5])
def test_obstacle_ahead_is_up_and_to_starboard_is_right(renderer, heading_rad):
    forward = np.array([np.cos(heading_rad), np.sin(heading_rad)])
    starboard = np.array([-np.sin(heading_rad), np.cos(heading_rad)])
    ahead = renderer.render(make_scene(heading_rad=heading_rad, circles=[(*(80 * forward), 15.0)]))
    row, col = _centroid(ahead, STATIC_OBSTACLE_RGB)
    assert row == pytest.approx(32 - 16, abs=1.0) and col == pytest.approx(32, abs=1.0)
    right = renderer.render(
        make_scene(heading_rad=heading_rad, circles=[(*(80 * starboard), 15.0)])
    )
    row, col = _centroid(right, STATIC_OBSTACLE_RGB)
    assert row == pytest.approx(32, abs=1.0) and col == pytest.approx(32 + 16, abs=1.0)


def test_scale_is_five_metres_per_pixel(renderer):
    image = renderer.render(make_scene(circles=[(100.0, 0.0, 25.0)]))
    rows, cols = np.nonzero(_mask(image, STATIC_OBSTACLE_RGB))
    assert cols.max() - cols.min() + 1 == pytest.approx(10, abs=1)  # 50 m diameter
    assert 32 - rows.mean() == pytest.approx(20, abs=1)  # 100 m ahead


def test_quarter_turn_to_starboard_rotates_the_picture_anticlockwise(renderer):
    scene = _busy_scene(heading_rad=0.4)
    turned = _busy_scene(heading_rad=0.4 + np.pi / 2)
    before, after = renderer.render(scene), renderer.render(turned)
    for rgb in (STATIC_OBSTACLE_RGB, VESSEL_OBSTACLE_RGB, PATH_RGB):
        r0, c0 = _centroid(before, rgb)
        r1, c1 = _centroid(after, rgb)
        # offsets (down, right) from the array centre: anticlockwise by 90 deg maps (dr, dc) to
        # (-dc, dr); pygame's circle rasterisation is not rotation-symmetric to the pixel
        mid = 31.5
        assert (r1 - mid, c1 - mid) == pytest.approx((-(c0 - mid), r0 - mid), abs=1.01)
    assert np.mean(np.all(np.rot90(before) == after, axis=2)) > 0.97


def test_trail_extends_behind_the_vessel_and_is_limited_to_trail_s():
    scene = make_scene(
        heading_rad=0.0, trail_m=np.stack((np.linspace(-150, -1, 150), np.zeros(150)), axis=1)
    )
    full = EgoImageRenderer(trail_s=100).render(scene)
    rows, cols = np.nonzero(_mask(full, TRAIL_RGB))
    assert rows.min() >= 32 and np.all(np.abs(cols - 32) <= 1)
    assert rows.max() - 32 == pytest.approx(100 / 5, abs=1)  # last 100 positions, 1 m apart
    short = EgoImageRenderer(trail_s=20).render(scene)
    assert _mask(short, TRAIL_RGB).sum() < _mask(full, TRAIL_RGB).sum()
    assert not _mask(EgoImageRenderer(trail_s=0).render(scene), TRAIL_RGB).any()


def test_surface_reuse_leaves_no_residue(renderer):
    a, b = _busy_scene(0.3), make_scene(heading_rad=2.0)
    first = renderer.render(a)
    renderer.render(b)
    assert np.array_equal(renderer.render(a), first)


def test_far_geometry_is_not_drawn(renderer):
    scene = make_scene(
        circles=[(400.0, 0.0, 30.0)],
        hulls=[pentagon(10.0, (0.0, 500.0), 0.0)],
        path_points_m=np.array([[1000.0, -500.0], [1000.0, 500.0]]),
    )
    image = renderer.render(scene)
    colours = {tuple(int(v) for v in rgb) for rgb in image.reshape(-1, 3)}
    assert colours == {WATER_RGB, OWN_VESSEL_RGB}


def test_path_clipping_keeps_only_segments_near_the_view():
    path = np.stack((np.linspace(-1000, 1000, 2001), np.zeros(2001)), axis=1)
    runs = polyline_runs_in_box(path, (0.0, 0.0), 100.0)
    assert len(runs) == 1 and runs[0][0, 0] >= -101 and runs[0][-1, 0] <= 101
    # a sparse polyline crossing the view with both ends outside is kept
    sparse = np.array([[-500.0, 0.0], [500.0, 0.0]])
    assert len(polyline_runs_in_box(sparse, (0.0, 0.0), 100.0)) == 1
    # two separate passes through the view (joined outside it) give two runs
    hairpin = np.array([[-500.0, -50.0], [500.0, -50.0], [500.0, 50.0], [-500.0, 50.0]])
    runs = polyline_runs_in_box(hairpin, (0.0, 0.0), 100.0)
    assert [run.tolist() for run in runs] == [hairpin[:2].tolist(), hairpin[2:].tolist()]


def test_sparse_path_across_the_view_is_drawn(renderer):
    image = renderer.render(make_scene(path_points_m=np.array([[-500.0, 20.0], [500.0, 20.0]])))
    rows, cols = np.nonzero(_mask(image, PATH_RGB))
    assert rows.size >= 60 and np.all(np.abs(cols - (32 + 4)) <= 1)


def test_bad_construction_is_rejected():
    with pytest.raises(ValueError, match="size_px"):
        EgoImageRenderer(size_px=0)
    with pytest.raises(ValueError, match="view_m"):
        EgoImageRenderer(view_m=-1.0)
    with pytest.raises(ValueError, match="trail_s"):
        EgoImageRenderer(trail_s=-3)


def test_thin_polyline_keeps_ends_and_spacing():
    s = np.linspace(0.0, 100.0, 1001)  # 0.1 m apart
    path = np.stack((s, np.sin(s / 10.0)), axis=1)
    thin = thin_polyline(path, 2.5)
    assert np.array_equal(thin[0], path[0]) and np.array_equal(thin[-1], path[-1])
    assert 40 <= len(thin) <= 50
    steps = np.hypot(*np.diff(thin[:-1], axis=0).T)
    assert steps.min() >= 2.5 - 0.2 and steps.max() <= 2.5 + 0.2
    assert all(any(np.array_equal(p, q) for q in path) for p in thin[::7])  # original points
