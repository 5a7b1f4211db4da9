"""The full-scene renderer: frame shape, overlay and rays visible, human mode headless."""

from __future__ import annotations

import numpy as np
import pytest
from _scenes import make_scene, pentagon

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


def test_scene_content_is_drawn(renderer):
    empty = renderer.render(make_scene(path_points_m=_scene().path_points_m), {}, None)
    full = renderer.render(_scene(), {}, None)
    assert np.any(empty != full, axis=2).sum() > 500


def test_human_mode_draws_to_a_window_and_returns_none():
    human = SceneRenderer("human", width_px=320, height_px=240)
    try:
        assert human.render(_scene(), {"step": 1}, None) is None
        assert human.render(_scene(), {"step": 2}, Rangefinder().measure(_scene())) is None
    finally:
        human.close()
    human.close()  # closing twice is harmless


def test_bad_mode_is_rejected():
    with pytest.raises(ValueError, match="render_mode must be one of"):
        SceneRenderer("ansi")
