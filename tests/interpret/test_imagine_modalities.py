"""The imagine episode loop on every observation the env offers, with an untrained nano model."""

import csv

import numpy as np
import pytest
from PIL import Image

from auv_ray.algorithms.dreamerv2.dreamer_model import DreamerV2Model
from auv_ray.experiments.environments import create_env
from auv_ray.interpret import imagination, imagined_episodes

CONTEXT, HORIZON = 3, 5
OBSERVATIONS = {
    "image": {"image": True, "lidar": False, "vector": False},
    "lidar": {"image": False, "lidar": True, "vector": False},
    "vector": {"image": False, "lidar": False, "vector": True},
}


def _env_and_model(observation):
    env = create_env("auv_ray/MovingObstacles-v0", {"observation": OBSERVATIONS[observation]})
    model = DreamerV2Model(
        env.observation_space, env.action_space, {"model_size": "nano", "seed": 0}
    )
    return env, model


@pytest.mark.parametrize("observation", sorted(OBSERVATIONS))
def test_every_modality_gets_its_errors_and_pictures(observation, tmp_path):
    env, model = _env_and_model(observation)
    errors, counts = imagined_episodes.imagine_episodes(
        env, model, range(7, 9), CONTEXT, HORIZON, tmp_path, pictures=1
    )
    assert len(errors) == 2
    rows = list(csv.DictReader((tmp_path / "episode_0" / "errors.csv").open()))
    assert len(rows) == CONTEXT + HORIZON
    has_image = observation == "image"
    assert all((r["image_mse"] != "") == has_image for r in rows)
    assert all((r["image_mse_empty"] != "") == has_image for r in rows)
    assert all((r["range_mse"] != "") == (not has_image) for r in rows)
    assert all((r["range_mse_empty"] != "") == (not has_image) for r in rows)
    assert all(float(r["dense_mse"]) >= 0 for r in rows)
    shown = {p.name for p in (tmp_path / "episode_0").iterdir()}
    if has_image:
        assert {"strip.png", "truth_vs_prediction.gif", "dense.png"} <= shown
        assert len(counts) == 2 and set(counts[0]) >= {"path_true", "static_obstacle_seen_true"}
    else:
        assert {"rangefinder.png", "dense.png"} <= shown and counts == []
        with Image.open(tmp_path / "episode_0" / "rangefinder.png") as picture:
            assert picture.width > 3 * picture.height  # a row of polar panels
    # pictures only for the first episode, numbers for both
    assert {p.name for p in (tmp_path / "episode_1").iterdir()} == {"errors.csv"}


def test_the_vector_observation_splits_into_dense_and_sector_closeness():
    env, _ = _env_and_model("vector")
    obs, _ = env.reset(seed=0)
    split = imagined_episodes.split_modalities(np.stack([obs, obs]), 7)
    assert split.image is None and split.dense.shape == (2, 7) and split.ranges.shape == (2, 9)
    np.testing.assert_array_equal(split.ranges[0], obs[7:16])
    angles = imagined_episodes.range_angles(env, 9)
    assert angles.shape == (9,) and np.all(np.diff(angles) > 0)  # port astern to starboard astern
    assert abs(angles[4]) < 0.05  # the middle sector looks dead ahead


def test_class_summary_and_markdown_report_the_image_rates(tmp_path):
    env, model = _env_and_model("image")
    errors, counts = imagined_episodes.imagine_episodes(
        env, model, range(7, 10), CONTEXT, HORIZON, tmp_path, pictures=0
    )
    summary = imagination.horizon_summary(errors, CONTEXT)
    classes = imagination.class_summary(counts, CONTEXT)
    path = imagination.write_class_csv(classes, CONTEXT, tmp_path / "classes.csv")
    rows = list(csv.DictReader(path.open()))
    assert len(rows) == CONTEXT + HORIZON and "static_obstacle_seen_recall" in rows[0]
    imagination.plot_class_summary(classes, CONTEXT, tmp_path / "classes.png")
    text = imagination.summary_markdown(summary, CONTEXT, "ckpt", classes)
    assert "| image MSE, nothing there |" in text and "| path recall |" in text
    assert "True pixels over all steps and episodes: path " in text
