"""The LOS-COLAV reward: presets, per-term values, gym-auv's worked numbers, validation."""

from __future__ import annotations

import numpy as np
import pytest
from _scenes import make_scene, pentagon

from auv_ray.envs.rangefinder import Rangefinder
from auv_ray.envs.reward import (
    DEFAULT_REWARD_PRESET,
    REWARD_PARAM_RANGES,
    REWARD_PRESETS,
    REWARD_TERMS,
    angular_weights,
    los_colav_reward,
    reward_params,
    validate_reward_params,
)

RF = Rangefinder()
OPEN_WATER = RF.measure(make_scene())
STEADY_SURGE_MPS = 1.289  # full thrust, straight (thesis)
NORTH = np.array([1.0, 0.0])


def _reward(params, velocity=(0.0, 0.0), reading=OPEN_WATER, collision=False, goal=False):
    terms = los_colav_reward(
        params, np.asarray(velocity, float), NORTH, RF.ray_angles_body_rad, reading, collision, goal
    )
    assert set(terms) == set(REWARD_TERMS)
    return terms, sum(terms.values())


def test_presets_are_complete_and_within_their_ranges():
    assert DEFAULT_REWARD_PRESET in REWARD_PRESETS
    for name, params in REWARD_PRESETS.items():
        assert set(params) == set(REWARD_PARAM_RANGES), name
        validate_reward_params(params)


def test_thesis_preset_is_table_3_5():
    p = REWARD_PRESETS["thesis"]
    assert (p["gamma_theta"], p["gamma_x"], p["gamma_v_y"]) == (10.0, 0.1, 1.0)
    assert (p["lambda_"], p["path_reward_scale"], p["negative_multiplier"]) == (0.5, 1.5, 2.0)
    assert (p["colav_reward_scale"], p["existence_reward"], p["collision_reward"]) == (
        0.2,
        -0.55,
        -500.0,
    )
    assert p["reward_scale"] == 1.0 and p["goal_reward"] == 0.0


@pytest.mark.parametrize(
    ("velocity", "expected"),
    [
        ((STEADY_SURGE_MPS, 0.0), 0.637),  # full speed at the look-ahead point
        ((-STEADY_SURGE_MPS, 0.0), -2.26),  # full speed away from it
        ((0.0, 0.0), -0.33),  # standing still
        ((0.0, STEADY_SURGE_MPS), -0.33),  # crossing the look-ahead direction
    ],
)
def test_gym_auv_worked_values_in_open_water(velocity, expected):
    _, total = _reward(reward_params("gym-auv-fe7dbb9"), velocity)
    assert total == pytest.approx(expected, abs=5e-3)


def test_collision_and_goal_steps():
    params = reward_params("gym-auv-fe7dbb9")
    terms, total = _reward(params, (STEADY_SURGE_MPS, 0.0), collision=True)
    assert total == pytest.approx(-150.0)
    assert terms["collision"] == total
    _, plain = _reward(params, (STEADY_SURGE_MPS, 0.0))
    terms, goal = _reward(params, (STEADY_SURGE_MPS, 0.0), goal=True)
    assert goal - plain == pytest.approx(6.0) and terms["goal"] == pytest.approx(6.0)
    _, thesis_collision = _reward(reward_params("thesis"), collision=True)
    assert thesis_collision == -500.0


def test_backwards_is_penalised_by_the_negative_multiplier():
    params = reward_params("thesis")
    forward, _ = _reward(params, (1.0, 0.0))
    backward, _ = _reward(params, (-1.0, 0.0))
    assert backward["path"] == pytest.approx(-2.0 * forward["path"])
    no_multiplier, _ = _reward(reward_params("thesis", negative_multiplier=1.0), (-1.0, 0.0))
    assert no_multiplier["path"] == pytest.approx(-forward["path"])


@pytest.mark.parametrize(("gap_m", "expected"), [(20.0, -0.46), (5.0, -3.1), (2.0, -4.8)])
def test_colav_matches_gym_auv_for_a_circle_dead_ahead(gap_m, expected):
    """gym-auv's numbers (17-vertex ring circle, radius 10) within 3 %: our circle is exact."""
    reading = RF.measure(make_scene(circles=[(10.0 + gap_m, 0.0, 10.0)]))
    terms, _ = _reward(reward_params("gym-auv-fe7dbb9"), reading=reading)
    assert terms["colav"] == pytest.approx(expected, rel=0.03)


def test_obstacle_ahead_costs_more_than_astern_and_approach_more_than_static():
    params = reward_params("gym-auv-fe7dbb9")
    ahead, _ = _reward(params, reading=RF.measure(make_scene(circles=[(25.0, 0.0, 10.0)])))
    astern, _ = _reward(params, reading=RF.measure(make_scene(circles=[(-25.0, 0.0, 10.0)])))
    assert ahead["colav"] < astern["colav"] < 0.0
    hull = pentagon(10.0, (25.0, 0.0), np.pi)
    static = RF.measure(make_scene(hulls=[hull], velocities=[(0.0, 0.0)]))
    approaching = RF.measure(make_scene(hulls=[hull], velocities=[(-2.0, 0.0)]))
    receding = RF.measure(make_scene(hulls=[hull], velocities=[(2.0, 0.0)]))
    c_static = _reward(params, reading=static)[0]["colav"]
    c_approach = _reward(params, reading=approaching)[0]["colav"]
    c_recede = _reward(params, reading=receding)[0]["colav"]
    assert c_approach < c_static == pytest.approx(c_recede)
    # v_y enters as exp(gamma_v_y * v_y): 2 m/s dead ahead, 2 cos(theta) on the rays beside it
    assert np.exp(1.9) < c_approach / c_static <= np.exp(2.0) + 1e-9


def test_colav_is_negligible_in_open_water():
    terms, _ = _reward(reward_params("gym-auv-fe7dbb9"))
    assert -1e-4 < terms["colav"] < 0.0


def test_angular_weights():
    w = angular_weights(RF.ray_angles_body_rad, 10.0)
    assert w[127] == 1.0 and w.argmax() == 127
    assert w.sum() == pytest.approx(28.39, abs=0.01)  # gym-auv's sum of weights for 256 rays


def test_terms_sum_to_the_reward_and_scale_is_global():
    params = reward_params("gym-auv-fe7dbb9")
    reading = RF.measure(make_scene(circles=[(30.0, 5.0, 10.0)]))
    terms, total = _reward(params, (1.0, 0.3), reading)
    assert total == pytest.approx(sum(terms.values()))
    doubled, doubled_total = _reward(
        reward_params("gym-auv-fe7dbb9", reward_scale=1.2), (1.0, 0.3), reading
    )
    assert doubled_total == pytest.approx(2.0 * total)
    assert doubled["colav"] == pytest.approx(2.0 * terms["colav"])


def test_bad_parameters_are_rejected_by_name():
    with pytest.raises(KeyError, match="reward preset 'nope'"):
        reward_params("nope")
    with pytest.raises(KeyError, match="reward.gamma_z"):
        reward_params("thesis", gamma_z=1.0)
    with pytest.raises(ValueError, match=r"reward.lambda_ must be a number in \[0, 1\], got"):
        reward_params("thesis", lambda_=1.5)
    params = dict(REWARD_PRESETS["thesis"])
    del params["gamma_x"]
    with pytest.raises(KeyError, match="reward.gamma_x is missing"):
        validate_reward_params(params)


def test_non_finite_inputs_raise():
    with pytest.raises(ValueError, match="path"):
        _reward(reward_params("thesis"), (np.nan, 0.0))


# ------------------------------------------------- thesis eq. 3.16 on scripted trajectories

SUCCESS_SEED = 0  # PathFollowing seed for still / circle / backwards / success
PROGRESS_SEEDS = range(1, 10)  # MovingObstacles seeds searched for a collision after progress


def _wrap(angle_rad):
    return (angle_rad + np.pi) % (2 * np.pi) - np.pi


def _toward_lookahead(obs):
    """Full thrust, steering onto the look-ahead point (dense[4] = heading error / pi)."""
    return np.array([1.0, np.clip(3.0 * np.pi * obs["dense"][4], -1, 1)], dtype=np.float32)


def _away_from_lookahead(obs):
    """Full thrust, steering to point away from the look-ahead point (the vessel cannot reverse)."""
    away = _wrap(np.pi * obs["dense"][4] + np.pi)
    return np.array([1.0, np.clip(3.0 * away, -1, 1)], dtype=np.float32)


def _still(obs):
    return np.array([-1.0, 0.0], dtype=np.float32)  # no thrust


def _circle(obs):
    return np.array([1.0, 1.0], dtype=np.float32)  # full thrust, full turn


def _episode(env_id, preset, policy, seed):
    import gymnasium as gym

    import auv_ray.envs  # noqa: F401  (registers the ids)

    env = gym.make(env_id, config={"observation": {"image": False}, "reward": {"preset": preset}})
    obs, info = env.reset(seed=seed)
    total = 0.0
    while True:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        total += reward
        if terminated or truncated:
            env.close()
            return total, info


_RETURNS: dict[str, dict[str, float]] = {}


def _class_returns(preset: str) -> dict[str, float]:
    """Episode returns of the thesis Table 3.3 classes, driven by scripted policies."""
    if preset not in _RETURNS:
        pf = "auv_ray/PathFollowing-v0"
        returns = {}
        returns["backwards"], _ = _episode(pf, preset, _away_from_lookahead, SUCCESS_SEED)
        returns["circle"], _ = _episode(pf, preset, _circle, SUCCESS_SEED)
        returns["still"], _ = _episode(pf, preset, _still, SUCCESS_SEED)
        returns["success"], info = _episode(pf, preset, _toward_lookahead, SUCCESS_SEED)
        assert info["reached_goal"] and not info["collision"]
        for seed in PROGRESS_SEEDS:  # the LOS follower ignores obstacles: find it colliding late
            ret, info = _episode("auv_ray/MovingObstacles-v0", preset, _toward_lookahead, seed)
            if info["collision"] and info["progress"] >= 0.5:
                returns["progress"] = ret
                break
        else:
            pytest.fail(f"no MovingObstacles seed in {PROGRESS_SEEDS} collides after 50 % progress")
        _RETURNS[preset] = returns
    return _RETURNS[preset]


_THESIS_PROGRESS_REASON = (
    "thesis preset: a collision costs the full -500 (no reward_scale, no lambda weighting), more "
    "than the ~0.42 per step earned while progressing; the LOS follower colliding at 75 % "
    "progress after 647 steps returns about -314 (gym-auv-fe7dbb9: about +207)"
)

_ORDERINGS = {
    "backwards < circle": lambda r: r["backwards"] < r["circle"],
    # "circle ~ still": circling is closer to standing still than going backwards is
    "circle ~ still": lambda r: abs(r["circle"] - r["still"]) < abs(r["backwards"] - r["still"]),
    "circle < 0 and still < 0": lambda r: r["circle"] < 0 and r["still"] < 0,
    "0 < progress": lambda r: 0 < r["progress"],
    "progress < success": lambda r: r["progress"] < r["success"],
}


@pytest.mark.parametrize(
    ("preset", "ordering"),
    [
        pytest.param(
            preset,
            ordering,
            marks=(
                [pytest.mark.xfail(strict=True, reason=_THESIS_PROGRESS_REASON)]
                if (preset, ordering) == ("thesis", "0 < progress")
                else []
            ),
        )
        for preset in ("gym-auv-fe7dbb9", "thesis")
        for ordering in _ORDERINGS
    ],
)
def test_eq_3_16_ordering_on_scripted_trajectories(preset, ordering):
    """R(backwards) < R(circle) ~ R(still) < 0 < R(progress) < R(success) (thesis eq. 3.16)."""
    returns = _class_returns(preset)
    assert _ORDERINGS[ordering](returns), {k: round(v, 1) for k, v in returns.items()}


def test_radial_speed_reaches_the_reward_in_the_env():
    """HeadOn: the oncoming vessel's v_y is measured and raises the colav penalty (gym-auv: 0)."""
    import dataclasses

    import gymnasium as gym

    import auv_ray.envs  # noqa: F401  (registers the ids)

    env = gym.make("auv_ray/HeadOn-v0", config={"observation": {"image": False}})
    env.reset(seed=3)
    params = reward_params(DEFAULT_REWARD_PRESET)
    for _ in range(60):
        _, _, terminated, truncated, info = env.step(np.array([-1.0, 0.0], dtype=np.float32))
        assert not (terminated or truncated)
        reading = env.unwrapped.rangefinder_reading
        if reading.radial_speed_mps.max() > 0.0:
            break
    else:
        pytest.fail("the oncoming vessel never showed a positive radial speed")
    velocity = np.zeros(2)  # the colav term does not depend on the own velocity
    without_vy = dataclasses.replace(reading, radial_speed_mps=np.zeros_like(reading.distances_m))
    assert info["reward_terms"]["colav"] < _reward(params, velocity, without_vy)[0]["colav"]
    assert info["reward_terms"]["colav"] == pytest.approx(
        _reward(params, velocity, reading)[0]["colav"]
    )
    env.close()
