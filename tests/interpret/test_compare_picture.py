"""The comparison picture: held-out success on a log env-step axis with k/M tick labels."""

import pytest

from auv_ray.interpret import comparison_plots


@pytest.mark.parametrize(
    ("steps", "label"),
    [(500, "500"), (1_000, "1 k"), (20_000, "20 k"), (400_000, "400 k"), (1_300_000, "1.3 M")],
)
def test_env_step_ticks_read_in_k_and_m(steps, label):
    assert comparison_plots.steps_label(steps) == label


def test_training_success_is_not_a_panel():
    assert [metric for metric, _ in comparison_plots.CURVE_PANELS] == ["progress", "episode_return"]
    assert all(label.startswith("training mean") for _, label in comparison_plots.CURVE_PANELS)
