"""Per-class recall and precision of predicted ego images, and the nothing-there yardstick."""

import numpy as np
import pytest

from auv_ray.envs.auv_env import IMAGE_SIZE_PX, IMAGE_TRAIL_S, IMAGE_VIEW_M
from auv_ray.envs.image import (
    IMAGE_COLOURS_BY_NAME,
    OWN_VESSEL_RGB,
    WATER_RGB,
    EgoImageRenderer,
    nothing_there_scene,
)
from auv_ray.experiments.environments import create_env
from auv_ray.interpret import image_metrics, imagination

PALETTE = IMAGE_COLOURS_BY_NAME
OBSTACLE_RGB = {
    "static_obstacle": np.array(PALETTE["static_obstacle"]),
    "vessel_obstacle": np.array(PALETTE["vessel_obstacle"]),
}


def _frames_with_everything(n_steps=4):
    """Water frames with a 1-px path line, a static disc and a small vessel block."""
    frames = np.empty((n_steps, 64, 64, 3), dtype=np.uint8)
    frames[:] = WATER_RGB
    frames[:, 10, 5:60] = PALETTE["path"]
    yy, xx = np.mgrid[:64, :64]
    frames[:, (yy - 40) ** 2 + (xx - 20) ** 2 <= 25] = PALETTE["static_obstacle"]
    frames[:, 50:52, 45:48] = PALETTE["vessel_obstacle"]
    frames[:, 30:34, 31:33] = OWN_VESSEL_RGB
    return frames


def _mover_env():
    env = create_env("auv_ray/MovingObstacles-v0", {"observation": {"image": True}})
    return env


def test_a_perfect_prediction_scores_recall_and_precision_one():
    truth = _frames_with_everything()
    rates = image_metrics.rates(image_metrics.class_counts(truth, truth, PALETTE))
    for name in image_metrics.CLASSES:
        np.testing.assert_array_equal(rates[f"{name}_recall"], 1.0)
        np.testing.assert_array_equal(rates[f"{name}_precision"], 1.0)


def test_an_empty_prediction_scores_path_and_obstacle_recall_zero():
    truth = _frames_with_everything()
    empty = np.empty_like(truth)
    empty[:] = WATER_RGB
    empty[:, 30:34, 31:33] = OWN_VESSEL_RGB
    counts = image_metrics.class_counts(truth, empty, PALETTE)
    rates = image_metrics.rates(counts)
    for name in image_metrics.CLASSES:
        assert (counts[f"{name}_true"] > 0).all()
        np.testing.assert_array_equal(rates[f"{name}_recall"], 0.0)
        assert np.isnan(rates[f"{name}_precision"]).all()  # nothing predicted: undefined


def test_a_one_pixel_shift_is_found_with_the_tolerance_and_missed_without():
    truth = _frames_with_everything()
    shifted = np.roll(truth, 1, axis=1)  # everything one row down
    with_tolerance = image_metrics.rates(image_metrics.class_counts(truth, shifted, PALETTE))
    exact = image_metrics.rates(image_metrics.class_counts(truth, shifted, PALETTE, tolerance_px=0))
    for name in image_metrics.CLASSES:
        np.testing.assert_array_equal(with_tolerance[f"{name}_recall"], 1.0)
        np.testing.assert_array_equal(with_tolerance[f"{name}_precision"], 1.0)
        assert (exact[f"{name}_recall"] < 1.0).all()
    np.testing.assert_array_equal(exact["path_recall"], 0.0)  # a 1-px line shifted by 1 px
    two_rows = np.roll(truth, 2, axis=1)
    far = image_metrics.rates(image_metrics.class_counts(truth, two_rows, PALETTE))
    np.testing.assert_array_equal(far["path_recall"], 0.0)


def test_predicted_colours_count_for_the_nearest_palette_colour():
    truth = _frames_with_everything()
    noisy = np.clip(truth.astype(int) + 12, 0, 255).astype(np.uint8)  # a blurry decoder's tint
    rates = image_metrics.rates(image_metrics.class_counts(truth, noisy, PALETTE))
    np.testing.assert_array_equal(rates["path_recall"], 1.0)
    np.testing.assert_array_equal(rates["static_obstacle_recall"], 1.0)


def test_obstacles_split_into_seen_in_the_context_and_entering_later():
    truth = _frames_with_everything(6)
    labels = np.zeros(truth.shape[:3], dtype=np.int32)
    static = (truth == OBSTACLE_RGB["static_obstacle"]).all(-1)
    labels[static] = 1
    truth[:3, 50:52, 45:48] = WATER_RGB  # the vessel enters the view at step 3
    vessel = (truth == OBSTACLE_RGB["vessel_obstacle"]).all(-1)
    labels[vessel] = 2
    prediction = truth.copy()
    prediction[3:, 50:52, 45:48] = WATER_RGB  # the model misses the newcomer
    counts = image_metrics.class_counts(truth, prediction, PALETTE, labels, context=3)
    rates = image_metrics.rates(counts)
    np.testing.assert_array_equal(rates["static_obstacle_seen_recall"], 1.0)
    assert np.isnan(rates["static_obstacle_new_recall"]).all()
    np.testing.assert_array_equal(rates["vessel_obstacle_new_recall"][3:], 0.0)
    assert np.isnan(rates["vessel_obstacle_seen_recall"]).all()


def test_pooled_rates_add_counts_not_ratios():
    truth = _frames_with_everything(2)
    half = truth.copy()
    half[:, 10, 5:32] = WATER_RGB  # finds 27 of 55 path pixels (with the 1-px tolerance: 28)
    counts = [
        image_metrics.class_counts(truth, truth, PALETTE),
        image_metrics.class_counts(truth, half, PALETTE),
    ]
    pooled = image_metrics.rates(image_metrics.pooled_counts(counts))
    single = image_metrics.rates(counts[1])
    expected = (55 + single["path_recall"][0] * 55) / 110
    assert pooled["path_recall"][0] == pytest.approx(expected)


def test_obstacle_labels_mark_exactly_the_obstacle_pixels_of_the_image():
    env = _mover_env()
    obs, _ = env.reset(seed=3)
    renderer = EgoImageRenderer(IMAGE_SIZE_PX, IMAGE_VIEW_M, IMAGE_TRAIL_S)
    checked = 0
    for _ in range(60):
        image = obs["image"]
        labels = renderer.obstacle_labels(env.unwrapped.scene)
        on_obstacle = np.zeros(image.shape[:2], dtype=bool)
        for colour in OBSTACLE_RGB.values():
            on_obstacle |= (image == colour).all(-1)
        np.testing.assert_array_equal(labels > 0, on_obstacle)
        n_static = len(env.unwrapped.scene.circle_radii_m)
        static = (image == OBSTACLE_RGB["static_obstacle"]).all(-1)
        assert (labels[static] <= n_static).all() and (
            labels[on_obstacle & ~static] > n_static
        ).all()
        checked += int(on_obstacle.any())
        obs, *_ = env.step(np.array([1.0, 0.0], dtype=np.float32))
    assert checked > 10  # the check saw obstacles, not only water


def test_the_nothing_there_yardstick_is_the_error_of_water_with_the_own_vessel():
    env = _mover_env()
    obs, _ = env.reset(seed=3)  # no trail yet at the reset
    truth = obs["image"][None]
    empty = EgoImageRenderer(IMAGE_SIZE_PX, IMAGE_VIEW_M, IMAGE_TRAIL_S).render(
        nothing_there_scene(env.unwrapped.scene)
    )[None]
    water_and_vessel = np.empty_like(truth)
    water_and_vessel[:] = WATER_RGB
    own = (truth == np.array(OWN_VESSEL_RGB)).all(-1)
    water_and_vessel[own] = OWN_VESSEL_RGB
    np.testing.assert_array_equal(empty, water_and_vessel)
    errors = imagination.per_step_errors(truth, truth, None, None, 1, empty_images_T=empty)
    expected = ((truth.astype(float) - water_and_vessel.astype(float)) / 255.0) ** 2
    assert errors["image_mse_empty"][0] == pytest.approx(expected.mean())
    assert errors["image_mse_empty"][0] > 0  # the frame shows more than water and the vessel
    rates = image_metrics.rates(image_metrics.class_counts(truth, empty, PALETTE))
    assert rates["path_recall"][0] == 0.0


def test_rangefinder_errors_and_their_nothing_there_yardstick():
    true_ranges = np.zeros((6, 9))
    true_ranges[:, 4] = 0.5
    pred = true_ranges.copy()
    pred[3:, 4] = 0.0  # the model forgets the obstacle after the context
    errors = imagination.per_step_errors(
        None, None, None, None, 3, true_ranges_T=true_ranges, pred_ranges_T=pred
    )
    np.testing.assert_allclose(errors["range_mse"], [0, 0, 0, 0.25 / 9, 0.25 / 9, 0.25 / 9])
    np.testing.assert_allclose(errors["range_mse_empty"], 0.25 / 9)
    np.testing.assert_allclose(errors["range_mse_hold"][3:], 0.0)
    assert np.isnan(errors["image_mse"]).all()


def test_drawn_is_one_for_the_truth_zero_for_water_and_the_blend_in_between():
    truth = _frames_with_everything(2)
    water = np.empty_like(truth)
    water[:] = WATER_RGB
    blend = truth.astype(np.float64)
    blend = (0.25 * blend + 0.75 * np.asarray(WATER_RGB, dtype=np.float64)).astype(np.float64)
    for prediction, expected in ((truth, 1.0), (water, 0.0), (blend, 0.25)):
        rates = image_metrics.rates(image_metrics.class_counts(truth, prediction, PALETTE))
        for name in image_metrics.CLASSES:
            np.testing.assert_allclose(rates[f"{name}_drawn"], expected, atol=1e-9)
    # a faint quarter-strength drawing is still recall 0: it is nearer water than the class
    faint = image_metrics.rates(image_metrics.class_counts(truth, blend, PALETTE))
    np.testing.assert_array_equal(faint["path_recall"], 0.0)


def test_drawn_pools_as_a_pixel_weighted_mean():
    truth = _frames_with_everything(1)
    water = np.empty_like(truth)
    water[:] = WATER_RGB
    counts = [
        image_metrics.class_counts(truth, truth, PALETTE),  # drawn 1 on every true pixel
        image_metrics.class_counts(truth[:, :32], water[:, :32], PALETTE),  # fewer true pixels
    ]
    pooled = image_metrics.rates(image_metrics.pooled_counts(counts))
    n_full, n_half = counts[0]["path_true"][0], counts[1]["path_true"][0]
    assert pooled["path_drawn"][0] == pytest.approx(n_full / (n_full + n_half))
