"""Otter 3-DoF dynamics: published step responses, kinematics sign, integrator accuracy, actions."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from auv_ray.envs import dynamics

FULL_AHEAD = np.array([1.0, 0.0])
FULL_AHEAD_STARBOARD = np.array([1.0, 1.0])
FULL_AHEAD_PORT = np.array([1.0, -1.0])


def _rollout(action, n_steps, psi0_rad=0.0):
    state = np.array([0.0, 0.0, psi0_rad, 0.0, 0.0, 0.0])
    states = []
    for _ in range(n_steps):
        state = dynamics.step_with_action(state, action)
        states.append(state)
    return np.array(states)


def _lsoda_step(state, action):
    """One ZOH step with scipy's LSODA at tight tolerances: the reference integrator."""
    tau = dynamics.generalized_force(*dynamics.allocate_thrust(*dynamics.action_to_command(action)))
    solution = solve_ivp(
        lambda _t, s: dynamics.state_derivative(s, tau),
        (0.0, dynamics.STEP_S),
        state,
        method="LSODA",
        rtol=1e-10,
        atol=1e-12,
    )
    out = solution.y[:, -1].copy()
    out[2] = dynamics.wrap_angle(out[2])
    return out


def test_full_thrust_surge_step_response_matches_gym_auv():
    surge_mps = _rollout(FULL_AHEAD, 6)[:, 3]
    np.testing.assert_allclose(surge_mps, [0.975, 1.213, 1.271, 1.285, 1.288, 1.289], atol=1e-3)


def test_steady_surge_is_thrust_over_damping():
    surge_mps = _rollout(FULL_AHEAD, 30)[-1, 3]
    assert surge_mps == pytest.approx(100.0 / dynamics.SURGE_DAMPING, rel=1e-6)


@pytest.mark.parametrize("action, sign", [(FULL_AHEAD_STARBOARD, 1.0), (FULL_AHEAD_PORT, -1.0)])
def test_full_turn_settles_at_published_yaw_rate(action, sign):
    final = _rollout(action, 60)[-1]
    assert final[5] == pytest.approx(sign * 0.0866, abs=5e-4)
    assert final[3] == pytest.approx(1.286, abs=1e-3)
    assert final[4] == pytest.approx(-sign * 0.074, abs=1e-3)


def test_full_turn_yaw_rate_overshoots_after_one_second():
    assert _rollout(FULL_AHEAD_STARBOARD, 1)[0, 5] == pytest.approx(0.0913, abs=2e-4)


def test_zero_thrust_full_moment_settles_slow_turn():
    final = _rollout(np.array([-1.0, 1.0]), 80)[-1]
    assert final[5] == pytest.approx(0.064, abs=1e-3)
    assert final[3] == pytest.approx(0.08, abs=5e-3)


def test_vessel_moves_in_plus_psi_direction():
    final = _rollout(FULL_AHEAD, 60, psi0_rad=math.pi / 4)[-1]
    assert final[0] > 50.0
    assert final[0] == pytest.approx(final[1], rel=1e-9)


def test_course_follows_heading_when_sway_is_small():
    state = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    for _ in range(20):
        state = dynamics.step_with_action(state, np.array([1.0, 0.2]))
        velocity = dynamics.velocity_ned(state)
        course = math.atan2(velocity[1], velocity[0])
        sideslip = math.atan2(state[4], state[3])
        assert dynamics.wrap_angle(course - state[2]) == pytest.approx(sideslip, abs=1e-12)
        assert abs(dynamics.wrap_angle(course - state[2])) < 0.05


def test_positive_yaw_command_turns_clockwise_seen_from_above():
    final = _rollout(FULL_AHEAD_STARBOARD, 5)[-1]
    assert final[2] > 0.0 and final[5] > 0.0


def test_wrap_angle_is_half_open():
    assert dynamics.wrap_angle(math.pi) == -math.pi
    assert dynamics.wrap_angle(-math.pi) == -math.pi
    assert dynamics.wrap_angle(-1e-17) < math.pi
    assert dynamics.wrap_angle(7.0) == pytest.approx(7.0 - 2.0 * math.pi)


def test_heading_stays_wrapped_while_circling():
    psi = _rollout(FULL_AHEAD_STARBOARD, 300)[:, 2]
    assert np.all(psi >= -math.pi) and np.all(psi < math.pi)
    assert np.any(np.diff(psi) < -math.pi)  # it did wrap around


MANOEUVRES = {
    "straight": [FULL_AHEAD] * 20,
    "turn": [FULL_AHEAD_STARBOARD] * 20,
    "zigzag": [FULL_AHEAD_STARBOARD if (k // 8) % 2 else FULL_AHEAD_PORT for k in range(40)],
    "idle_turn": [np.array([-1.0, 1.0])] * 20,
    "random": list(np.random.default_rng(3).uniform(-1.0, 1.0, size=(40, 2))),
}


@pytest.mark.parametrize("name", sorted(MANOEUVRES))
def test_integrator_matches_lsoda_within_1e_6_relative(name):
    state = np.array([10.0, -5.0, math.pi / 4, 0.0, 0.0, 0.0])
    reference = state.copy()
    # Relative error against max(|value|, 1 unit) per component: [m], [m], [rad] and 0.1 of
    # a unit for the velocities, whose values are small.
    floor = np.array([1.0, 1.0, 1.0, 0.1, 0.1, 0.1])
    for action in MANOEUVRES[name]:
        state = dynamics.step_with_action(state, action)
        reference = _lsoda_step(reference, action)
        error = np.abs(state - reference)
        error[2] = abs(dynamics.wrap_angle(state[2] - reference[2]))
        assert np.all(error <= 1e-6 * np.maximum(np.abs(reference), floor)), (name, error)


def test_allocation_is_pseudo_inverse_within_limits():
    surge_n, yaw_nm = 60.0, 3.0
    f1, f2 = dynamics.allocate_thrust(surge_n, yaw_nm)
    b_matrix = np.array([[1.0, 1.0], [0.0, 0.0], [dynamics.LEVER_ARM_M, -dynamics.LEVER_ARM_M]])
    expected = np.linalg.pinv(b_matrix) @ np.array([surge_n, 0.0, yaw_nm])
    np.testing.assert_allclose([f1, f2], expected, rtol=1e-12)
    assert f1 - f2 == pytest.approx(2 * 1.2658 * yaw_nm, rel=1e-4)


def test_allocation_clips_each_propeller_to_0_100_newton():
    f1, f2 = dynamics.allocate_thrust(0.0, 5.0)
    assert f2 == 0.0 and f1 == pytest.approx(6.329, abs=1e-3)
    tau = dynamics.generalized_force(f1, f2)
    assert tau[0] == pytest.approx(6.329, abs=1e-3)
    assert tau[2] == pytest.approx(2.5, abs=1e-3)
    f1, f2 = dynamics.allocate_thrust(200.0, 100.0)
    assert f1 == 100.0 and 0.0 <= f2 <= 100.0


def test_action_mapping_endpoints():
    assert dynamics.action_to_command(np.array([-1.0, 0.0])) == (0.0, 0.0)
    assert dynamics.action_to_command(np.array([1.0, -1.0])) == (100.0, -5.0)
    assert dynamics.action_to_command(np.array([0.0, 0.5])) == (50.0, 2.5)


def test_out_of_range_finite_action_is_clipped():
    state = np.array([0.0, 0.0, 0.3, 0.5, 0.0, 0.0])
    clipped = dynamics.step_with_action(state, np.array([1.0, -1.0]))
    np.testing.assert_array_equal(dynamics.step_with_action(state, np.array([7.0, -3.0])), clipped)


@pytest.mark.parametrize("bad", [[np.nan, 0.0], [0.0, np.inf], [-np.inf, 1.0]])
def test_non_finite_action_raises_value_error(bad):
    with pytest.raises(ValueError, match="finite"):
        dynamics.step_with_action(np.zeros(6), np.array(bad))


def test_wrong_action_shape_raises_value_error():
    with pytest.raises(ValueError, match="shape"):
        dynamics.action_to_command(np.zeros(3))
