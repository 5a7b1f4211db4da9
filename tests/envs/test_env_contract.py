"""The Gymnasium contract of every registered id: check_env, determinism, pickling, spawn, ends."""

import multiprocessing
import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import auv_ray  # noqa: F401  (registers the ids)
from auv_ray.envs import ENV_IDS
from auv_ray.envs.auv_env import AUVEnv

OBSERVATION_MODES = {
    "image": {},
    "image_lidar": {"observation": {"lidar": True}},
    "dense_only": {"observation": {"image": False}},
    "lidar_only": {"observation": {"image": False, "lidar": True}},
    "vector": {"observation": {"vector": True}},
}


def _check_without_warnings(env_id, config):
    env = gym.make(env_id, config=config)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)
        env.reset(seed=0)  # through gym.make's passive checker as well
        env.step(env.action_space.sample())
    env.close()


@pytest.mark.parametrize("env_id", sorted(ENV_IDS))
def test_check_env_passes_without_warnings(env_id):
    _check_without_warnings(env_id, {})


@pytest.mark.parametrize("mode", sorted(OBSERVATION_MODES))
def test_check_env_passes_in_every_observation_mode(mode):
    _check_without_warnings("auv_ray/MovingObstacles-v0", OBSERVATION_MODES[mode])


def test_observation_spaces_per_mode():
    spaces = {m: AUVEnv(config=c).observation_space for m, c in OBSERVATION_MODES.items()}
    assert set(spaces["image"].spaces) == {"dense", "image"}
    assert spaces["image"]["dense"].shape == (7,) and spaces["image"]["dense"].dtype == np.float32
    assert (
        spaces["image"]["image"].shape == (64, 64, 3) and spaces["image"]["image"].dtype == np.uint8
    )
    assert set(spaces["image_lidar"].spaces) == {"dense", "image", "lidar"}
    assert spaces["image_lidar"]["lidar"].shape == (3, 256)
    assert set(spaces["dense_only"].spaces) == {"dense"}
    assert set(spaces["lidar_only"].spaces) == {"dense", "lidar"}
    assert isinstance(spaces["vector"], gym.spaces.Box)
    assert spaces["vector"].shape == (7 + 27,) and spaces["vector"].dtype == np.float32
    assert AUVEnv(
        config={"rangefinder": {"n_rays": 64}, "observation": {"lidar": True}}
    ).observation_space["lidar"].shape == (3, 64)


def _rollout(env, seed, n_steps, action_seed=0):
    actions = (
        np.random.default_rng(action_seed).uniform(-1.0, 1.0, size=(n_steps, 2)).astype(np.float32)
    )
    actions[:, 0] = np.abs(actions[:, 0])  # mostly ahead, so that things happen
    obs, info = env.reset(seed=seed)
    trajectory = [(obs, 0.0, False, False, info)]
    for action in actions:
        step = env.step(action)
        trajectory.append(step)
        if step[2] or step[3]:
            obs, info = env.reset()
            trajectory.append((obs, 0.0, False, False, info))
    return trajectory


def _assert_same(a, b):
    if isinstance(a, dict):
        assert a.keys() == b.keys()
        for key in a:
            _assert_same(a[key], b[key])
    elif isinstance(a, tuple | list):
        assert len(a) == len(b)
        for x, y in zip(a, b, strict=True):
            _assert_same(x, y)
    elif isinstance(a, np.ndarray):
        np.testing.assert_array_equal(a, b)
    else:
        assert a == b


def test_same_seed_gives_identical_rollouts():
    config = {"observation": {"lidar": True}}
    first = _rollout(AUVEnv(config=config), seed=7, n_steps=300)
    second = _rollout(AUVEnv(config=config), seed=7, n_steps=300)
    _assert_same(first, second)


def test_different_seeds_give_different_scenarios():
    env = AUVEnv()
    env.reset(seed=1)
    first = env.scenario
    env.reset(seed=2)
    second = env.scenario
    assert not np.array_equal(first.path.points_m[-1], second.path.points_m[-1])
    assert not np.array_equal(first.circles.centers_m, second.circles.centers_m)


def test_reset_without_seed_continues_the_generator():
    env = AUVEnv()
    env.reset(seed=3)
    first = env.scenario.circles.centers_m
    env.reset()
    assert not np.array_equal(first, env.scenario.circles.centers_m)


@pytest.mark.parametrize(
    "env_id", ["auv_ray/TestScenario1-v0", "auv_ray/TestScenario2-v0", "auv_ray/MovingObstacles-v0"]
)
def test_obstacles_do_not_accumulate_across_resets(env_id):
    env = gym.make(env_id).unwrapped
    counts = []
    for seed in (0, None, None, 5):
        env.reset(seed=seed)
        scene = env.scene
        counts.append((len(scene.circle_radii_m), len(scene.vessel_hulls_m)))
    assert len(set(counts)) == 1


def test_pickled_env_continues_identically():
    env = AUVEnv(config={"observation": {"lidar": True}})
    env.reset(seed=11)
    for _ in range(5):
        env.step(np.array([1.0, 0.3], dtype=np.float32))
    clone = pickle.loads(pickle.dumps(env))
    for _ in range(20):
        action = np.array([0.8, -0.4], dtype=np.float32)
        _assert_same(env.step(action), clone.step(action))


def _as_written_before_lookahead_modes_and_corners(state: dict) -> dict:
    """``state`` as an auv_ray without ``lookahead_mode`` and path corners pickled it."""
    older = dict(state)
    older["config"] = {k: v for k, v in state["config"].items() if k != "lookahead_mode"}
    del older["_path_corners_m"]
    return older


def test_state_from_an_older_version_continues_identically():
    env = AUVEnv(config={"observation": {"vector": True}})
    env.reset(seed=4)
    for _ in range(5):
        env.step(np.array([1.0, 0.2], dtype=np.float32))
    older = _as_written_before_lookahead_modes_and_corners(env.__getstate__())
    clone = AUVEnv.__new__(AUVEnv)
    clone.__setstate__(older)
    assert clone.config == env.config
    np.testing.assert_array_equal(clone._path_corners_m, env._path_corners_m)
    assert len(env._path_corners_m) > 0  # the check above compares something
    for _ in range(20):
        action = np.array([0.7, -0.3], dtype=np.float32)
        _assert_same(env.step(action), clone.step(action))


def test_exact_resume_restores_an_older_state_through_the_env():
    from auv_ray.experiments.exact_resume import capture_env_state, restore_env_state

    env = gym.make("auv_ray/MovingObstacles-v0", config={"observation": {"vector": True}})
    env.reset(seed=9)
    for _ in range(3):
        env.step(np.array([1.0, 0.0], dtype=np.float32))
    captured = capture_env_state(env)
    captured[-1]["own"] = _as_written_before_lookahead_modes_and_corners(captured[-1]["own"])
    fresh = gym.make("auv_ray/MovingObstacles-v0", config={"observation": {"vector": True}})
    restore_env_state(fresh, captured)
    for _ in range(10):
        action = np.array([0.9, 0.5], dtype=np.float32)
        _assert_same(env.step(action), fresh.step(action))


def _make_in_subprocess(queue):
    import sys

    import gymnasium as gym

    env = gym.make("auv_ray:auv_ray/MovingObstacles-v0")
    obs, _ = env.reset(seed=0)
    heavy = sorted(name for name in ("ray", "torch") if name in sys.modules)
    queue.put(({key: value.shape for key, value in obs.items()}, heavy))


def test_make_with_module_prefix_in_a_spawned_process():
    context = multiprocessing.get_context("spawn")
    queue = context.Queue()
    process = context.Process(target=_make_in_subprocess, args=(queue,))
    process.start()
    shapes, heavy_modules = queue.get(timeout=120)
    process.join(timeout=60)
    assert process.exitcode == 0
    assert shapes == {"dense": (7,), "image": (64, 64, 3)}
    assert heavy_modules == []  # the env package imports neither ray nor torch


def test_info_and_reward_terms():
    env = AUVEnv()
    _, info = env.reset(seed=0)
    assert {
        "collision",
        "reached_goal",
        "progress",
        "cross_track_error",
        "goal_distance",
        "state",
    } <= set(info)
    for _ in range(10):
        _, reward, _, _, info = env.step(np.array([1.0, 0.0], dtype=np.float32))
        assert reward == pytest.approx(sum(info["reward_terms"].values()), abs=1e-12)
    state = info["state"]
    assert state.shape == (6,) and -np.pi <= state[2] < np.pi
    assert info["goal_distance"] == pytest.approx(
        np.linalg.norm(env.scenario.path.end_m - state[:2])
    )
    np.testing.assert_array_equal(env.scene.position_m, state[:2])
    assert env.navigation.progress == info["progress"]
    assert env.rangefinder_reading.distances_m.shape == (env.rangefinder.n_rays,)
    assert env.reward_params == env._reward_params
    assert env.reward_params is not env._reward_params


def test_following_a_straight_path_from_the_start():
    env = gym.make("auv_ray/Crossing-v0", config={"observation": {"image": False}}).unwrapped
    env.reset(seed=0)
    for _ in range(20):
        obs, reward, terminated, _, info = env.step(np.array([1.0, 0.0], dtype=np.float32))
    assert not terminated
    assert abs(info["cross_track_error"]) < 1e-6
    assert info["progress"] == pytest.approx(info["state"][1] / 500.0)
    assert info["reward_terms"]["path"] > 0.0
    assert obs["dense"][0] == pytest.approx(info["state"][3] / 2.0)
    assert obs["dense"][4] == pytest.approx(0.0, abs=1e-6)  # pointing at the look-ahead point


def test_collision_terminates():
    env = gym.make("auv_ray/TestScenario3-v0", config={"observation": {"image": False}}).unwrapped
    env.reset(seed=0)
    n_steps = 0
    terminated = False
    while not terminated and n_steps < 200:
        _, reward, terminated, _, info = env.step(np.array([1.0, 0.0], dtype=np.float32))
        n_steps += 1
    assert terminated and info["collision"] and not info["reached_goal"]
    assert info["reward_terms"]["collision"] < 0.0 and reward == info["reward_terms"]["collision"]
    assert info["state"][1] == pytest.approx(75.0, abs=1.5)  # the wall's near side, 100 - 25 m
    assert 40 < n_steps < 80


def test_goal_terminates():
    config = {"observation": {"image": False}, "goal_progress": 0.05}
    env = gym.make("auv_ray/Crossing-v0", config=config).unwrapped
    env.reset(seed=0)
    for _ in range(100):
        _, _, terminated, _, info = env.step(np.array([1.0, 0.0], dtype=np.float32))
        if terminated:
            break
    assert terminated and info["reached_goal"] and not info["collision"]
    assert info["progress"] >= 0.05 and info["reward_terms"]["goal"] > 0.0


def test_truncation_at_max_episode_steps():
    env = AUVEnv("path_following", config={"max_episode_steps": 5, "observation": {"image": False}})
    env.reset(seed=0)
    flags = [env.step(np.zeros(2, dtype=np.float32))[3] for _ in range(5)]
    assert flags == [False] * 4 + [True]
    with pytest.raises(RuntimeError, match="max_episode_steps"):
        env.step(np.zeros(2, dtype=np.float32))
    env.reset()
    assert not env.step(np.zeros(2, dtype=np.float32))[3]


def test_truncation_when_the_return_falls_below_the_minimum():
    env = AUVEnv(
        "path_following", config={"min_cumulative_reward": -1.0, "observation": {"image": False}}
    )
    env.reset(seed=0)
    total = 0.0
    for _ in range(50):
        _, reward, terminated, truncated, _ = env.step(np.array([-1.0, 0.0], dtype=np.float32))
        total += reward
        if truncated:
            break
    assert truncated and not terminated and total < -1.0


def test_bad_inputs_raise_clear_errors():
    env = AUVEnv()
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(2, dtype=np.float32))
    env.reset(seed=0)
    with pytest.raises(ValueError, match="finite"):
        env.step(np.array([np.nan, 0.0], dtype=np.float32))
    with pytest.raises(ValueError, match="scenario"):
        AUVEnv("nope")
    with pytest.raises(ValueError, match="render_mode"):
        AUVEnv(render_mode="ascii")
    with pytest.raises(KeyError, match="observation.images"):
        gym.make("auv_ray/MovingObstacles-v0", config={"observation": {"images": True}})


def test_rgb_array_render_returns_a_frame():
    env = gym.make(
        "auv_ray/HeadOn-v0",
        render_mode="rgb_array",
        config={"render": {"width_px": 320, "height_px": 240}},
    )
    env.reset(seed=0)
    env.step(np.array([1.0, 0.0], dtype=np.float32))
    frame = env.render()
    assert frame.shape == (240, 320, 3) and frame.dtype == np.uint8
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 3
    env.close()


@pytest.mark.parametrize("seed", [0, 3])
def test_heading_error_controller_on_the_dense_observation_reaches_the_goal(seed):
    """With R(+psi) kinematics the observed heading error steers the vessel (not so in gym-auv)."""
    env = AUVEnv("path_following", config={"observation": {"image": False}})
    obs, _ = env.reset(seed=seed)
    n_steps, terminated, truncated = 0, False, False
    while not (terminated or truncated):
        turn = np.clip(3.0 * np.pi * obs["dense"][4], -1.0, 1.0)
        obs, _, terminated, truncated, info = env.step(np.array([1.0, turn], dtype=np.float32))
        n_steps += 1
    assert info["reached_goal"] and not info["collision"] and not truncated
    assert 600 < n_steps < 900  # gym-auv's course controller: 682-794 steps
