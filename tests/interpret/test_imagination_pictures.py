"""Imagination pictures and error numbers from arrays with a known answer (no model needed)."""

import csv

import numpy as np
import pytest
from PIL import Image

from auv_ray.interpret import imagination

CONTEXT, HORIZON = 5, 45


@pytest.fixture
def episode():
    rng = np.random.default_rng(1)
    truth = rng.integers(0, 256, (CONTEXT + HORIZON, 64, 64, 3), dtype=np.uint8)
    pred = truth.copy()
    pred[CONTEXT:, :8] = 0  # the prediction loses the top 8 rows after the context
    dense_true = rng.normal(size=(CONTEXT + HORIZON, 7))
    dense_pred = dense_true + np.linspace(0, 1, CONTEXT + HORIZON)[:, None]
    return truth, pred, dense_true, dense_pred


def test_errors_are_zero_where_prediction_is_right_and_exact_where_wrong(episode, tmp_path):
    truth, pred, dense_true, dense_pred = episode
    errors = imagination.per_step_errors(truth, pred, dense_true, dense_pred, CONTEXT)
    assert np.all(errors["image_mse"][:CONTEXT] == 0)
    t = CONTEXT + 3
    expected = ((truth[t, :8].astype(float) / 255) ** 2).sum() / truth[t].size
    assert errors["image_mse"][t] == pytest.approx(expected)
    np.testing.assert_allclose(errors["dense_mse"], np.linspace(0, 1, CONTEXT + HORIZON) ** 2)
    assert np.isnan(errors["image_mse_hold"][:CONTEXT]).all()
    held = ((truth[t].astype(float) - truth[CONTEXT - 1].astype(float)) / 255) ** 2
    assert errors["image_mse_hold"][t] == pytest.approx(held.mean())
    assert errors["dense_mse_hold"][t] == pytest.approx(
        ((dense_true[t] - dense_true[CONTEXT - 1]) ** 2).mean()
    )
    path = imagination.write_errors_csv(errors, CONTEXT, tmp_path / "errors.csv")
    rows = list(csv.DictReader(path.open()))
    assert len(rows) == CONTEXT + HORIZON
    assert [r["phase"] for r in rows].count("context") == CONTEXT
    assert float(rows[t]["image_mse"]) == pytest.approx(expected, rel=1e-5)


def test_strip_gif_and_dense_plot_have_the_promised_layout(episode, tmp_path):
    truth, pred, dense_true, dense_pred = episode
    strip = imagination.image_strip(truth, pred, CONTEXT, tmp_path / "strip.png")
    steps = imagination.strip_steps(CONTEXT + HORIZON, CONTEXT)
    assert steps[0] == CONTEXT - 1 and steps[-1] == CONTEXT + HORIZON - 1
    with Image.open(strip) as image:
        tile = 64 * imagination.STRIP_SCALE
        assert image.size == (
            imagination.ROW_LABEL_WIDTH_PX + len(steps) * (tile + 2),
            imagination.LABEL_HEIGHT_PX + 3 * (tile + 2),
        )
        pixels = np.asarray(image)
    # the truth tile of the first shown step is the upscaled truth frame
    top = imagination.LABEL_HEIGHT_PX
    left = imagination.ROW_LABEL_WIDTH_PX
    np.testing.assert_array_equal(
        pixels[top : top + tile : 3, left : left + tile : 3], truth[steps[0]]
    )
    gif = imagination.truth_vs_prediction_gif(truth, pred, CONTEXT, tmp_path / "anim.gif")
    with Image.open(gif) as image:
        assert image.n_frames == CONTEXT + HORIZON
        assert image.size == (
            2 * 64 * imagination.GIF_SCALE + 6,
            64 * imagination.GIF_SCALE + imagination.LABEL_HEIGHT_PX,
        )
    names = [f"f{i}" for i in range(7)]
    plot = imagination.dense_plot(dense_true, dense_pred, CONTEXT, names, tmp_path / "dense.png")
    with Image.open(plot) as image:
        assert image.size == (int(3.2 * 4 * 90), int(2.4 * 2 * 90))


def test_horizon_summary_averages_episodes_of_different_lengths(episode, tmp_path):
    truth, pred, dense_true, dense_pred = episode
    full = imagination.per_step_errors(truth, pred, dense_true, dense_pred, CONTEXT)
    short = imagination.per_step_errors(
        truth[:20], truth[:20], dense_true[:20], dense_true[:20], CONTEXT
    )
    summary = imagination.horizon_summary([full, short], CONTEXT)
    assert len(summary["step"]) == CONTEXT + HORIZON
    np.testing.assert_array_equal(summary["episodes"][:20], 2)
    np.testing.assert_array_equal(summary["episodes"][20:], 1)
    np.testing.assert_allclose(summary["dense_mse_mean"][:20], full["dense_mse"][:20] / 2)
    np.testing.assert_allclose(summary["dense_mse_mean"][20:], full["dense_mse"][20:])
    imagination.write_summary_csv(summary, tmp_path / "s.csv")
    assert len(list(csv.DictReader((tmp_path / "s.csv").open()))) == CONTEXT + HORIZON
    imagination.plot_summary(summary, CONTEXT, tmp_path / "s.png")
    text = imagination.summary_markdown(summary, CONTEXT, "ckpt")
    assert "| quantity | context (posterior) | +1 | +5 | +10 | +15 | +30 | +45 |" in text
    row = next(line for line in text.splitlines() if line.startswith("| dense MSE, world model"))
    cells = [cell.strip() for cell in row.strip("|").split("|")]
    assert float(cells[1]) == pytest.approx(np.mean(summary["dense_mse_mean"][:CONTEXT]), rel=1e-3)
    assert float(cells[-1]) == pytest.approx(summary["dense_mse_mean"][-1], rel=1e-3)
    assert "context (reconstruction) error" in text and "holding the last context frame" in text
    assert "nothing there" not in text  # no nothing-there frames were given
    np.testing.assert_allclose(summary["image_mse_hold_mean"][20:], full["image_mse_hold"][20:])


def test_gif_keeps_the_env_colours_exact(tmp_path):
    rng = np.random.default_rng(2)
    colours = np.array(
        [
            [160, 205, 255],
            [130, 170, 140],
            [0, 115, 115],
            [240, 240, 240],
            [255, 0, 0],
            [250, 155, 40],
        ],
        dtype=np.uint8,
    )
    truth = colours[rng.integers(0, len(colours), (12, 64, 64))]
    pred = rng.integers(
        0, 256, (12, 64, 64, 3), dtype=np.uint8
    )  # a noisy prediction needs many colours
    path = imagination.truth_vs_prediction_gif(truth, pred, 3, tmp_path / "a.gif")
    scale, top = imagination.GIF_SCALE, imagination.LABEL_HEIGHT_PX
    with Image.open(path) as gif:
        for t in (0, 7, 11):
            gif.seek(t)
            frame = np.asarray(gif.convert("RGB"))
            np.testing.assert_array_equal(frame[top::scale, : 64 * scale : scale][:64], truth[t])
