"""The full-scene renderer: frame shape, overlay and rays visible, human mode headless."""

from __future__ import annotations

import numpy as np
import pytest
from _scenes import make_scene, pentagon

from auv_ray.envs.image import PATH_RGB, STATIC_OBSTACLE_RGB, VESSEL_OBSTACLE_RGB, WATER_RGB
from auv_ray.envs.rangefinder import Rangefinder
from auv_ray.envs.rendering import SceneRenderer


def _scene():
    path = np.stack((np.linspace(-400, 400, 401), 60 * np.sin(np.linspace(0, 5, 401))), axis=1)
    return make_scene(
        position_m=(-300.0, 20.0),
        heading_rad=0.2,
        circles=[(-250.0, 30.0, 20.0), (100.0, -50.0, 30.0)],
        hulls=[pentagon(10.0, (-280.0, -40.0), 1.0)],
        velocities=[(0.0, 2.0)],
        path_points_m=path,
        trail_m=np.stack((np.linspace(-380, -301, 80), np.full(80, 20.0)), axis=1),
    )


@pytest.fixture(scope="module")
def renderer():
    r = SceneRenderer("rgb_array")
    yield r
    r.close()


def test_rgb_array_frame_shape_and_dtype(renderer):
    frame = renderer.render(_scene(), {"step": 3, "reward": 0.5, "progress": 0.1}, None)
    assert frame.shape == (600, 720, 3) and frame.dtype == np.uint8
    small = SceneRenderer("rgb_array", width_px=200, height_px=100)
    assert small.render(_scene(), {}, None).shape == (100, 200, 3)


def test_overlay_changes_pixels(renderer):
    plain = renderer.render(_scene(), {}, None)
    labelled = renderer.render(_scene(), {"step": 12, "reward": -0.33, "progress": 0.25}, None)
    changed = np.any(plain != labelled, axis=2)
    assert changed.sum() > 100
    rows, cols = np.nonzero(changed)
    assert rows.max() < 100 and cols.max() < 300  # the text sits in the top-left corner
    other = renderer.render(_scene(), {"step": 13, "reward": -0.33, "progress": 0.25}, None)
    assert np.any(other != labelled)


def test_rays_change_pixels(renderer):
    scene = _scene()
    reading = Rangefinder().measure(scene)
    assert (reading.hit_index >= 0).any()
    without = renderer.render(scene, {}, None)
    with_rays = renderer.render(scene, {}, reading)
    assert np.any(without != with_rays, axis=2).sum() > 200


def test_scene_content_is_drawn_where_it_is(renderer):
    scene = _scene()
    frame = renderer.render(scene, {}, None)
    to_px = renderer._view_transform(scene)  # the frame's own NED -> pixel map

    def colour_at(point_m) -> tuple[int, ...]:
        col, row = to_px(np.asarray(point_m, dtype=float))[0]
        return tuple(int(c) for c in frame[int(round(row)), int(round(col))])

    for center_m in np.asarray(scene.circle_centers_m):
        assert colour_at(center_m) == STATIC_OBSTACLE_RGB
    for hull_m in np.asarray(scene.vessel_hulls_m):
        assert colour_at(hull_m.mean(axis=0)) == VESSEL_OBSTACLE_RGB
    assert colour_at(scene.path_points_m[300]) == PATH_RGB  # far from vessel, trail, obstacles
    empty = renderer.render(make_scene(path_points_m=scene.path_points_m), {}, None)
    assert tuple(int(c) for c in empty[frame.shape[0] - 2, 2]) == WATER_RGB


def test_human_mode_shows_the_rgb_frame_in_its_window_and_returns_none():
    import pygame

    human = SceneRenderer("human", width_px=320, height_px=240)
    rgb = SceneRenderer("rgb_array", width_px=320, height_px=240)
    reading = Rangefinder().measure(_scene())
    try:
        assert human.render(_scene(), {"step": 1}, None) is None
        assert human.render(_scene(), {"step": 2}, reading) is None
        shown = pygame.surfarray.array3d(pygame.display.get_surface()).transpose(1, 0, 2)
        np.testing.assert_array_equal(shown, rgb.render(_scene(), {"step": 2}, reading))
    finally:
        human.close()
        rgb.close()
    human.close()  # closing twice is harmless


def test_bad_mode_is_rejected():
    with pytest.raises(ValueError, match="render_mode must be one of"):
        SceneRenderer("ansi")
