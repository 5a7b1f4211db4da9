"""Keyboard play, headless: key mapping, the play loop, the window and the recordings it makes."""

import gymnasium as gym
import numpy as np
import pytest

import auv_ray.envs  # noqa: F401
from auv_ray import play as play_cli
from auv_ray.interpret.keyboard_play import (
    PANEL_WIDTH_PX,
    PlayWindow,
    ScriptedKeys,
    keys_to_action,
    play,
    recording_path,
)
from auv_ray.interpret.recording import load_recording
from auv_ray.interpret.reward_replay import recompute_rewards


@pytest.mark.parametrize(
    "keys, expected",
    [
        ("", [-1, 0]),
        ("w", [1, 0]),
        ("a", [-1, -1]),
        ("d", [-1, 1]),
        ("wa", [1, -1]),
        ("wd", [1, 1]),
        ("ad", [-1, 0]),
        ("ws", [-1, 0]),  # stop wins
        ("W", [1, 0]),
    ],
)
def test_key_mapping(keys, expected):
    action = keys_to_action(set(keys))
    assert action.dtype == np.float32
    np.testing.assert_array_equal(action, expected)


def test_starboard_key_turns_the_heading_clockwise():
    env = gym.make("auv_ray/PathFollowing-v0", config={"observation": {"image": False}})
    _, info = env.reset(seed=0)
    psi0 = info["state"][2]
    for _ in range(10):
        _, _, _, _, info = env.step(keys_to_action({"w", "d"}))
    assert np.angle(np.exp(1j * (info["state"][2] - psi0))) > 0.1


def test_play_loop_records_each_episode_with_the_window(tmp_path):
    env = gym.make("auv_ray/PathFollowing-v0", render_mode="rgb_array")
    env.reset(seed=0)
    frame_shape = env.render().shape[:2]
    window = PlayWindow(frame_shape, fps=0)
    script = ["w"] * 12 + ["wd"] * 8 + ["R"] + ["a"] * 5 + ["Q", "w", "w"]
    try:
        recordings = play(env, ScriptedKeys(script), seed=7, window=window)
        pixels = window.pixels()
    finally:
        window.close()
    assert [r.n_steps for r in recordings] == [20, 5]
    assert [r.seed for r in recordings] == [7, 8]
    assert pixels.shape == (frame_shape[0], frame_shape[1] + PANEL_WIDTH_PX, 3)
    assert (
        len(np.unique(pixels[:, frame_shape[1] + 5 :].reshape(-1, 3), axis=0)) > 2
    )  # panel text drawn
    first = recordings[0]
    np.testing.assert_array_equal(first.actions[:12], np.tile([1.0, 0.0], (12, 1)))
    np.testing.assert_array_equal(first.actions[12:], np.tile([1.0, 1.0], (8, 1)))
    assert first.states.shape == (21, 6) and first.distances_m.shape == (20, 256)
    assert first.states[-1, 3] > first.states[1, 3] > 0  # thrust accelerates the vessel
    recomputed, terms, names = recompute_rewards(first, first.reward_params)
    np.testing.assert_array_equal(recomputed, first.rewards)
    assert names == first.reward_term_names
    np.testing.assert_allclose(terms.sum(axis=1), first.rewards)

    path = first.save(tmp_path / "run.npz")
    loaded = load_recording(path)
    assert (
        loaded.n_steps == 20
        and loaded.env_id == "auv_ray/PathFollowing-v0"
        and loaded.label == "human"
    )
    np.testing.assert_array_equal(loaded.rewards, first.rewards)
    np.testing.assert_array_equal(loaded.actions, first.actions)
    np.testing.assert_allclose(
        recompute_rewards(loaded, loaded.reward_params)[0], first.rewards, rtol=1e-5, atol=1e-6
    )


def test_recording_paths_number_later_episodes(tmp_path):
    base = tmp_path / "run.npz"
    assert recording_path(base, 0) == base
    assert recording_path(base, 2) == tmp_path / "run_2.npz"


def test_bad_record_file_and_env_get_one_line_errors(capsys):
    assert play_cli.main(["--record", "run.json"]) == 2
    assert "--record must name a .npz file" in capsys.readouterr().err
    assert play_cli.main(["--env", "auv_ray/NoSuchEnv-v0"]) == 2
    assert "unknown environment 'auv_ray/NoSuchEnv-v0'" in capsys.readouterr().err


def test_loading_a_bad_recording_is_a_clear_error(tmp_path):
    with pytest.raises(FileNotFoundError, match="recording not found"):
        load_recording(tmp_path / "missing.npz")
    np.savez(tmp_path / "other.npz", x=np.zeros(3))
    with pytest.raises(ValueError, match="not an auv_ray recording: missing meta"):
        load_recording(tmp_path / "other.npz")
    (tmp_path / "text.npz").write_text("hello")
    with pytest.raises(ValueError, match="is not a recording .npz file"):
        load_recording(tmp_path / "text.npz")


def test_play_refuses_an_env_that_is_not_auv_ray():
    with pytest.raises(TypeError, match="is not an auv_ray AUVEnv"):
        play(gym.make("CartPole-v1"), ScriptedKeys(["w"]))
