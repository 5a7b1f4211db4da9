"""The perception probe trains the arm's own world model on driven, seeded, truncated episodes."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

import dreamer_perception  # noqa: E402


@pytest.fixture(scope="module")
def built():
    return dreamer_perception.build("retnorm-entropy1e-2-bf16-kl0.1-cnn32-z32", seed=3)


def test_the_arm_is_built_as_its_runs_get_it(built):
    config, module, _ = built
    size = module.model.size
    assert (size.cnn_depth, size.stoch, size.classes) == (32, 32, 32)  # the arm's overrides
    assert config.loss_config().kl_scale == 0.1 and config.loss_config().precision == "bfloat16"
    assert module.model.seed == 3 == config.seed
    assert set(module.model.obs_shapes) == {"image", "dense"}


def test_driven_windows_are_seeded_and_enter_replay_as_truncated_episodes(built):
    config, _, env = built
    first = dreamer_perception.driven_windows(env, [7, 8], 40, noise=0.3, extras=True)
    again = dreamer_perception.driven_windows(env, [7, 8], 40, noise=0.3, extras=True)
    other = dreamer_perception.driven_windows(env, [7, 8], 40, noise=0.0, extras=False)
    for a, b in zip(first, again, strict=True):
        assert np.array_equal(a.actions, b.actions) and np.array_equal(
            a.obs["image"], b.obs["image"]
        )
        assert a.labels is not None and a.labels.shape == a.obs["image"].shape[:3]
    assert not np.array_equal(first[0].actions, other[0].actions)  # the noise is applied
    assert other[0].labels is None  # no extras asked for
    replay = dreamer_perception.fill_replay(config, env, first)
    assert replay.get_num_episodes() == 2
    assert replay.get_num_timesteps() == sum(len(w.actions) for w in first)
    batch = replay.sample(4, 8)
    assert batch["obs"]["image"].shape == (4, 8, 64, 64, 3)
    assert not batch["is_terminated"].any()  # truncated, never terminal


def test_an_unknown_arm_is_refused_in_one_line():
    with pytest.raises(SystemExit) as info:
        dreamer_perception.arm_by_name("kl0.01")
    message = str(info.value)
    assert message.startswith("unknown arm 'kl0.01'; known: current, probe") and "\n" not in message
