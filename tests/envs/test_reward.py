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
    assert w.sum() == pytest.approx(28.39, abs=0.01)  # facts: sum of weights for 256 rays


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
    with pytest.raises(ValueError, match=r"reward.lambda_ must be a number in \[0.0, 1.0\]"):
        reward_params("thesis", lambda_=1.5)
    params = dict(REWARD_PRESETS["thesis"])
    del params["gamma_x"]
    with pytest.raises(KeyError, match="reward.gamma_x is missing"):
        validate_reward_params(params)


def test_non_finite_inputs_raise():
    with pytest.raises(ValueError, match="path"):
        _reward(reward_params("thesis"), (np.nan, 0.0))
