"""DreamerV2 replay: window shapes, episode boundaries, time alignment, eviction, state."""

import gymnasium as gym
import numpy as np
import pytest
from ray.rllib.env.single_agent_episode import SingleAgentEpisode

from auv_ray.algorithms.dreamerv2.replay import DreamerReplayBuffer

OBS_SPACE = gym.spaces.Box(-1e6, 1e6, (1,), np.float32)
ACT_SPACE = gym.spaces.Box(-2.0, 2.0, (1,), np.float32)


def make_episode(first_obs, n, terminated=False, truncated=False, action_offset=0.0):
    """Episode with obs k (k = first_obs..first_obs+n), action a_k = 0.01*k, reward r_k = k+1."""
    episode = SingleAgentEpisode(observation_space=OBS_SPACE, action_space=ACT_SPACE)
    episode.add_env_reset(observation=np.array([first_obs], np.float32))
    for k in range(n):
        episode.add_env_step(
            observation=np.array([first_obs + k + 1], np.float32),
            action=np.array([0.01 * (first_obs + k) + action_offset], np.float32),
            reward=float(first_obs + k + 1),
            terminated=terminated and k == n - 1,
            truncated=truncated and k == n - 1,
        )
    episode.to_numpy()
    return episode


def test_window_shapes_and_dtypes():
    buffer = DreamerReplayBuffer(OBS_SPACE, ACT_SPACE, capacity=1000, seed=0)
    buffer.add([make_episode(0, 30)])
    batch = buffer.sample(4, 8)
    assert batch["obs"].shape == (4, 8, 1)
    assert batch["prev_actions"].shape == (4, 8, 1)
    for key in ("rewards", "is_first", "is_terminated"):
        assert batch[key].shape == (4, 8)
        assert batch[key].dtype == np.float32
    assert np.all(batch["is_first"][:, 0] == 1.0)


def test_alignment_pinned_on_a_hand_made_episode():
    buffer = DreamerReplayBuffer(OBS_SPACE, ACT_SPACE, capacity=1000, seed=1)
    buffer.add([make_episode(0, 5, terminated=True)], actions_in_env_space=True)  # obs 0..5
    for _ in range(20):
        batch = buffer.sample(8, 3)
        for b in range(8):
            for t in range(3):
                o = int(batch["obs"][b, t, 0])
                if batch["is_first"][b, t]:
                    assert batch["prev_actions"][b, t, 0] == 0.0
                    assert batch["rewards"][b, t] == 0.0
                else:
                    # a_{o-1} = 0.01 (o-1) in env units [-2, 2] -> agent units / 2.
                    np.testing.assert_allclose(
                        batch["prev_actions"][b, t, 0], 0.005 * (o - 1), atol=1e-6
                    )
                    assert batch["rewards"][b, t] == float(o)  # reward that led to obs o
                    assert int(batch["obs"][b, t - 1, 0]) == o - 1
                assert batch["is_terminated"][b, t] == float(o == 5)


def test_is_first_at_every_junction_and_short_episodes_kept():
    buffer = DreamerReplayBuffer(OBS_SPACE, ACT_SPACE, capacity=1000, seed=2)
    # Obs values encode the episode: episode e holds values 100e .. 100e+2 (3 rows each).
    buffer.add([make_episode(100 * e, 2) for e in range(5)])
    batch = buffer.sample(16, 10)
    obs = batch["obs"][..., 0].astype(int)
    assert batch["is_first"].sum() >= 16 * 10 / 3  # junctions inside every window
    for b in range(16):
        for t in range(1, 10):
            same_episode_next_step = (
                obs[b, t] // 100 == obs[b, t - 1] // 100 and obs[b, t] == obs[b, t - 1] + 1
            )
            assert bool(batch["is_first"][b, t]) == (not same_episode_next_step)
            if batch["is_first"][b, t]:
                assert obs[b, t] % 100 == 0  # a continuation starts at an episode's first row


def test_truncation_is_never_terminal():
    buffer = DreamerReplayBuffer(OBS_SPACE, ACT_SPACE, capacity=1000, seed=3)
    buffer.add([make_episode(0, 4, truncated=True)])
    for _ in range(20):
        assert buffer.sample(8, 5)["is_terminated"].sum() == 0.0


def test_chunks_of_one_episode_are_concatenated():
    episode = SingleAgentEpisode(observation_space=OBS_SPACE, action_space=ACT_SPACE)
    episode.add_env_reset(observation=np.array([0.0], np.float32))
    chunks = []
    for k in range(6):
        if k in (2, 4):
            chunks.append(episode)
            episode = episode.cut()
        episode.add_env_step(
            observation=np.array([k + 1.0], np.float32),
            action=np.array([0.01 * k], np.float32),
            reward=k + 1.0,
            terminated=k == 5,
        )
    chunks.append(episode)
    buffer = DreamerReplayBuffer(OBS_SPACE, ACT_SPACE, capacity=1000, seed=4)
    for chunk in chunks:
        chunk.to_numpy()
        buffer.add([chunk])
    assert buffer.get_num_episodes() == 1
    assert buffer.get_num_timesteps() == 7
    assert buffer.get_added_timesteps() == 6
    batch = buffer.sample(32, 7)
    starts_at_zero = batch["obs"][:, 0, 0] == 0.0
    assert starts_at_zero.any()
    row = np.flatnonzero(starts_at_zero)[0]
    np.testing.assert_array_equal(batch["obs"][row, :, 0], np.arange(7))
    np.testing.assert_array_equal(batch["is_first"][row], [1, 0, 0, 0, 0, 0, 0])
    np.testing.assert_array_equal(batch["is_terminated"][row], [0, 0, 0, 0, 0, 0, 1])


def test_discrete_actions_are_one_hot():
    space = gym.spaces.Discrete(3)
    episode = SingleAgentEpisode(observation_space=OBS_SPACE, action_space=space)
    episode.add_env_reset(observation=np.array([0.0], np.float32))
    for k in range(4):
        episode.add_env_step(observation=np.array([k + 1.0], np.float32), action=k % 3, reward=0.0)
    episode.to_numpy()
    buffer = DreamerReplayBuffer(OBS_SPACE, space, capacity=100, seed=5)
    buffer.add([episode])
    batch = buffer.sample(16, 5)
    for b in range(16):
        for t in range(5):
            o = int(batch["obs"][b, t, 0])
            expected = np.zeros(3) if batch["is_first"][b, t] else np.eye(3)[(o - 1) % 3]
            np.testing.assert_array_equal(batch["prev_actions"][b, t], expected)


def test_dict_observations_keep_dtypes():
    space = gym.spaces.Dict(
        {
            "dense": gym.spaces.Box(-1, 1, (7,), np.float32),
            "image": gym.spaces.Box(0, 255, (8, 8, 3), np.uint8),
        }
    )
    episode = SingleAgentEpisode(observation_space=space, action_space=ACT_SPACE)
    episode.add_env_reset(observation=space.sample())
    for _ in range(10):
        episode.add_env_step(observation=space.sample(), action=ACT_SPACE.sample(), reward=1.0)
    episode.to_numpy()
    buffer = DreamerReplayBuffer(space, ACT_SPACE, capacity=100, seed=6)
    buffer.add([episode])
    batch = buffer.sample(2, 4)
    assert (
        batch["obs"]["image"].shape == (2, 4, 8, 8, 3) and batch["obs"]["image"].dtype == np.uint8
    )
    assert batch["obs"]["dense"].shape == (2, 4, 7) and batch["obs"]["dense"].dtype == np.float32


def test_fifo_eviction_keeps_capacity_and_newest_rows():
    buffer = DreamerReplayBuffer(OBS_SPACE, ACT_SPACE, capacity=25, seed=7)
    for e in range(10):
        buffer.add([make_episode(100 * e, 9)])  # 10 rows each
        assert buffer.get_num_timesteps() <= 25
    assert buffer.get_num_timesteps() == 25
    assert buffer.get_metrics()["num_rows_evicted_lifetime"] == 75
    values = buffer.sample(64, 4)["obs"][..., 0]
    assert values.min() >= 705  # only the newest 25 rows: 705..709, 800..809, 900..909
    assert {int(v) // 100 for v in values.ravel()} == {7, 8, 9}


def test_state_round_trip_continues_identically():
    buffer = DreamerReplayBuffer(OBS_SPACE, ACT_SPACE, capacity=50, seed=8)
    open_episode = make_episode(0, 3)
    buffer.add([make_episode(100 * e, 7) for e in range(1, 6)] + [open_episode])
    state = buffer.get_state()
    restored = DreamerReplayBuffer(OBS_SPACE, ACT_SPACE, capacity=1, seed=123)
    restored.set_state(state)
    assert restored.get_num_timesteps() == buffer.get_num_timesteps()
    continuation = open_episode.cut()
    continuation.add_env_step(
        observation=np.array([4.0], np.float32), action=np.array([0.03], np.float32), reward=4.0
    )
    continuation.to_numpy()
    for b in (buffer, restored):
        b.add([continuation])
    assert restored.get_num_episodes() == buffer.get_num_episodes()
    first, second = buffer.sample(8, 6), restored.sample(8, 6)
    for key in first:
        np.testing.assert_array_equal(first[key], second[key])


def test_same_seed_same_windows_other_seed_differs():
    def windows(seed):
        buffer = DreamerReplayBuffer(OBS_SPACE, ACT_SPACE, capacity=1000, seed=seed)
        buffer.add([make_episode(100 * e, 20) for e in range(5)])
        return buffer.sample(8, 6)["obs"]

    np.testing.assert_array_equal(windows(0), windows(0))
    assert not np.array_equal(windows(0), windows(1))


def test_bad_arguments_raise():
    with pytest.raises(ValueError, match="capacity"):
        DreamerReplayBuffer(OBS_SPACE, ACT_SPACE, capacity=0)
    with pytest.raises(ValueError, match="empty"):
        DreamerReplayBuffer(OBS_SPACE, ACT_SPACE, capacity=10).sample(1, 2)
    with pytest.raises(ValueError, match="Box or Discrete"):
        DreamerReplayBuffer(OBS_SPACE, gym.spaces.MultiBinary(2), capacity=10)
