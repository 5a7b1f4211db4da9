"""The Table 3.3 classifier on synthetic trajectories with known behaviour."""

import numpy as np
import pytest

from auv_ray.interpret.trajectory_classes import ClassificationRule, classify, trajectory_features


def _trajectory(speed_mps, yaw_rate_rps, steps=400, heading0=0.0):
    """Integrate a unicycle at constant speed and yaw rate; returns [T+1, 6] states."""
    states = np.zeros((steps + 1, 6))
    states[0, 2] = heading0
    for t in range(steps):
        x, y, psi = states[t, :3]
        psi_next = psi + yaw_rate_rps
        states[t + 1, :3] = (
            x + speed_mps * np.cos(psi),
            y + speed_mps * np.sin(psi),
            np.angle(np.exp(1j * psi_next)),
        )
        states[t + 1, 3:] = speed_mps, 0.0, yaw_rate_rps
    return states


GOAL_M = np.array([800.0, 0.0])


def _classify(states, reached=False, collision=False):
    goal_m = GOAL_M
    distance = np.linalg.norm(states[:, :2] - goal_m, axis=1)
    progress = np.clip(states[:, 0] / goal_m[0], 0.0, 1.0)
    features = trajectory_features(states, progress, distance, reached, collision)
    return classify(features, ClassificationRule()), features


def test_each_behaviour_gets_its_class():
    assert _classify(_trajectory(1.2, 0.0))[0] == "progress"
    assert _classify(_trajectory(1.2, 0.0), reached=True)[0] == "success"
    assert _classify(_trajectory(1.2, 0.0), reached=True, collision=True)[0] == "progress"
    assert _classify(_trajectory(1.2, 0.0, heading0=np.pi))[0] == "backwards"
    assert _classify(_trajectory(0.05, 0.0))[0] == "still"
    label, features = _classify(_trajectory(1.2, 0.09))
    assert label == "circle" and features.net_turns > 5


def test_short_aimless_wandering_is_other():
    assert _classify(_trajectory(1.0, 0.0, steps=20, heading0=np.pi / 2))[0] == "other"


def test_heading_wrap_does_not_fake_turns():
    # A vessel that points along +-pi and wiggles across the wrap never turned a full circle.
    states = _trajectory(0.0, 0.0, steps=50)
    states[:, 2] = np.where(np.arange(51) % 2 == 0, np.pi - 0.01, -np.pi + 0.01)
    features = trajectory_features(states, np.zeros(51), np.ones(51), False, False)
    assert features.net_turns < 0.01


def test_bad_states_shape_is_rejected():
    with pytest.raises(ValueError, match="states must have shape"):
        trajectory_features(np.zeros((5, 4)), np.zeros(5), np.zeros(5), False, False)
