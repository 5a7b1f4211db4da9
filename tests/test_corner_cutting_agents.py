"""``benchmarks/corner_cutting.py --agents``: trained agents' episode files, pooled per mode."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

import corner_cutting  # noqa: E402
import learning_common  # noqa: E402

from auv_ray.envs.episode_metrics import EpisodeOutcome  # noqa: E402


def _outcome(cte_m: float, near_m: float, success: bool = True) -> EpisodeOutcome:
    return EpisodeOutcome(
        success=success,
        collision=not success,
        progress=1.0,
        mean_cross_track_error_m=cte_m,
        length=100,
        episode_return=10.0,
        mean_cross_track_error_near_corners_m=near_m,
    )


def _write(folder: Path, name: str, outcomes: list[EpisodeOutcome]) -> None:
    learning_common.write_episodes(folder / name, outcomes)


def test_last_milestone_of_every_seed_pooled_per_algorithm_env_and_mode(tmp_path):
    _write(tmp_path, "ppo_path_seed0_12000.csv", [_outcome(90.0, 90.0, False)])  # earlier: unused
    _write(tmp_path, "ppo_path_seed0_25000.csv", [_outcome(10.0, 20.0)])
    _write(tmp_path, "ppo_path_seed1_25000.csv", [_outcome(12.0, 30.0, False)])
    _write(tmp_path, "ppo_tangent_seed0_25000.csv", [_outcome(5.0, 6.0)])
    _write(tmp_path, "ppo_tangent_on_PathFollowing-v0_seed0_25000.csv", [_outcome(3.0, math.nan)])
    groups = corner_cutting.agent_outcomes(tmp_path, "auv_ray/MovingObstacles-v0")
    assert set(groups) == {
        ("ppo", "auv_ray/MovingObstacles-v0", "path"),
        ("ppo", "auv_ray/MovingObstacles-v0", "tangent"),
        ("ppo", "auv_ray/PathFollowing-v0", "tangent"),
    }
    path = groups["ppo", "auv_ray/MovingObstacles-v0", "path"]
    assert path["seeds"] == [0, 1] and path["env_steps"] == [25000]
    row = corner_cutting.summarize("auv_ray/MovingObstacles-v0", "path", path["outcomes"])
    assert row["episodes"] == 2 and row["success_rate"] == 0.5 and row["collision_rate"] == 0.5
    assert row["cte_m_mean"] == 11.0 and row["cte_near_corners_m_mean"] == 25.0
    # an episode that never came near a corner counts overall only
    alone = groups["ppo", "auv_ray/PathFollowing-v0", "tangent"]["outcomes"]
    row = corner_cutting.summarize("auv_ray/PathFollowing-v0", "tangent", alone)
    assert row["cte_m_mean"] == 3.0 and row["episodes_near_corners"] == 0


def test_a_file_of_another_name_is_refused_by_name(tmp_path):
    _write(tmp_path, "ppo_seed0_25000.csv", [_outcome(1.0, 1.0)])  # no look-ahead mode
    with pytest.raises(SystemExit, match="ppo_seed0_25000.csv: not an episodes file"):
        corner_cutting.agent_outcomes(tmp_path, "auv_ray/MovingObstacles-v0")
