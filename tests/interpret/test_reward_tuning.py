"""Reward tuning on the shipped recordings and fresh ones: recomputation, classes, report files."""

import json
import math

import gymnasium as gym
import numpy as np
import pytest
from PIL import Image

import auv_ray.envs  # noqa: F401
from auv_ray import reward_tuning
from auv_ray.envs.reward import REWARD_PRESETS
from auv_ray.interpret import scripted_drivers
from auv_ray.interpret.recording import load_recording
from auv_ray.interpret.reward_replay import recompute_rewards, resolve_reward_params
from auv_ray.interpret.trajectory_classes import TRAJECTORY_CLASSES

SHIPPED = sorted(reward_tuning.SHIPPED_RECORDINGS_DIR.glob("*.npz"))


def test_shipped_recordings_are_small_and_replay_to_their_recorded_rewards():
    assert len(SHIPPED) >= 5
    assert sum(p.stat().st_size for p in SHIPPED) < 600_000
    for path in SHIPPED:
        recording = load_recording(path)
        recomputed, _, _ = recompute_rewards(recording, recording.reward_params)
        np.testing.assert_allclose(
            recomputed,
            recording.rewards,
            rtol=1e-5,
            atol=1e-5,
            err_msg=f"{path.name}: the reward changed since it was recorded; "
            "rerun scripts/make_recordings.py",
        )


def test_default_run_classifies_every_table_3_3_class_and_writes_the_report(tmp_path, capsys):
    assert reward_tuning.main(["--out", str(tmp_path)]) == 0
    assert "eq. 3.16" in capsys.readouterr().out
    report = json.loads((tmp_path / "reward_tuning.json").read_text())
    classes = {t["trajectory_class"] for t in report["trajectories"]}
    assert set(TRAJECTORY_CLASSES) <= classes
    for trajectory in report["trajectories"]:
        assert trajectory["recomputed_return"] == pytest.approx(
            trajectory["recorded_return"], rel=1e-6, abs=1e-4
        )
        expected = trajectory["file"].split("_")[0]
        assert trajectory["trajectory_class"] == expected
    assert report["ordering_holds"] == (not report["violations"])
    assert report["violations"] == [
        c["label"] for c in report["checks"] if c["status"] == "violated"
    ]
    markdown = (tmp_path / "reward_tuning.md").read_text()
    assert "R(backwards) < R(circle)" in markdown and "cumulative_rewards.png" in markdown
    with Image.open(tmp_path / "cumulative_rewards.png") as image:
        assert image.size == (800, 450)


def test_other_parameters_change_the_returns_as_the_reward_says(tmp_path):
    still = [p for p in SHIPPED if p.name.startswith("still")]
    base = reward_tuning.run(still, out_dir=tmp_path / "base")
    doubled = reward_tuning.run(
        still, assignments=["existence_reward=-1.1"], out_dir=tmp_path / "doubled"
    )
    # Standing still in open water: only the existence term is non-zero (path term is 0 at rest).
    base_return = base["trajectories"][0]["recomputed_return"]
    assert doubled["trajectories"][0]["recomputed_return"] == pytest.approx(
        2 * base_return, rel=1e-3
    )
    thesis = reward_tuning.run(still, preset="thesis", out_dir=tmp_path / "thesis")
    assert thesis["params"] == REWARD_PRESETS["thesis"]
    scale_ratio = (
        REWARD_PRESETS["thesis"]["reward_scale"] / REWARD_PRESETS["gym-auv-fe7dbb9"]["reward_scale"]
    )
    assert thesis["trajectories"][0]["recomputed_return"] == pytest.approx(
        base_return * scale_ratio, rel=1e-3
    )


def test_fresh_recording_with_its_own_preset_equals_the_env_rewards(tmp_path):
    env = gym.make(
        "auv_ray/MovingObstacles-v0",
        config={"observation": {"image": False}, "reward": {"preset": "thesis"}},
    )
    recording = scripted_drivers.drive_episode(
        env, scripted_drivers.follow, seed=3, label="test", max_steps=120
    )
    assert recording.reward_params == REWARD_PRESETS["thesis"]
    recomputed, _, _ = recompute_rewards(recording, resolve_reward_params(preset="thesis"))
    np.testing.assert_array_equal(recomputed, recording.rewards)
    other, _, _ = recompute_rewards(recording, resolve_reward_params(preset="gym-auv-fe7dbb9"))
    assert np.abs(other - recording.rewards).max() > 0.01


def test_bad_inputs_get_one_line_errors(tmp_path, capsys):
    assert reward_tuning.main([str(tmp_path / "nowhere.npz")]) == 2
    assert "recording path does not exist" in capsys.readouterr().err
    assert reward_tuning.main([str(tmp_path)]) == 2
    assert "no .npz recordings in folder" in capsys.readouterr().err
    assert reward_tuning.main(["--set", "gamma_q=1", "--out", str(tmp_path)]) == 2
    assert "reward.gamma_q is not a reward parameter" in capsys.readouterr().err
    assert reward_tuning.main(["--set", "gamma_x=-3", "--out", str(tmp_path)]) == 2
    assert "reward.gamma_x must be a number in [0, 10], got -3.0" in capsys.readouterr().err
    assert reward_tuning.main(["--set", "gamma_x", "--out", str(tmp_path)]) == 2
    assert "--set expects key=value" in capsys.readouterr().err
    assert reward_tuning.main(["--preset", "nope", "--out", str(tmp_path)]) == 2
    assert "reward preset 'nope' is unknown" in capsys.readouterr().err


def _sideways(state, velocity_ned_mps, lookahead_unit_ned, reading, step):
    """Across the path at full thrust: in 20 s neither progress nor backwards, circle nor still."""
    desired = math.atan2(lookahead_unit_ned[1], lookahead_unit_ned[0]) + math.pi / 2
    return scripted_drivers.steer_to(float(state[2]), desired)  # state[2]: heading [rad]


def test_a_run_with_nothing_to_compare_says_so_and_why(tmp_path, capsys):
    env = gym.make("auv_ray/PathFollowing-v0", config={"observation": {"image": False}})
    recording = scripted_drivers.drive_episode(env, _sideways, seed=0, label="me", max_steps=20)
    path = recording.save(tmp_path / "me.npz")

    assert reward_tuning.main([str(path), "--out", str(tmp_path / "out")]) == 0

    closing = capsys.readouterr().out.strip().splitlines()[-1]
    assert closing.startswith(
        "eq. 3.16 not checked: no trajectory falls in a class that eq. 3.16 orders "
        "(1 of class other)."
    )
    assert "holds" not in closing
    report = json.loads((tmp_path / "out" / "reward_tuning.json").read_text())
    assert [t["trajectory_class"] for t in report["trajectories"]] == ["other"]
    assert all(c["status"] == "not checked" for c in report["checks"])
    markdown = (tmp_path / "out" / "reward_tuning.md").read_text()
    assert "Nothing could be checked: no trajectory falls in a class" in markdown


def test_a_run_that_checks_pairs_says_how_many(tmp_path, capsys):
    still = [p for p in SHIPPED if p.name.startswith("still")]
    assert reward_tuning.main([*map(str, still), "--out", str(tmp_path)]) == 0
    closing = capsys.readouterr().out.strip().splitlines()[-1]
    report = json.loads((tmp_path / "reward_tuning.json").read_text())
    checked = sum(c["status"] != "not checked" for c in report["checks"])
    assert 0 < checked < len(report["checks"])  # still against 0 only
    assert closing.startswith(f"eq. 3.16 holds for the {checked} of {len(report['checks'])}")
