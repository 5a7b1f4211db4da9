"""The Otter USV path-following and collision-avoidance environments (Gymnasium).

Importing this package registers every id in :data:`ENV_IDS` with Gymnasium; it imports only
gymnasium, so ``import auv_ray`` stays light. The environment class and the config helpers are
loaded on first attribute access::

    import gymnasium as gym
    env = gym.make("auv_ray:auv_ray/MovingObstacles-v0", config={"observation": {"lidar": True}})
"""

from __future__ import annotations

import importlib
from typing import Any

import gymnasium as gym

# Gymnasium id -> scenario name in auv_ray.envs.scenarios.SCENARIOS
ENV_IDS: dict[str, str] = {
    "auv_ray/MovingObstacles-v0": "moving_obstacles",
    "auv_ray/PathFollowing-v0": "path_following",
    "auv_ray/TestScenario1-v0": "test_scenario_1",
    "auv_ray/TestScenario2-v0": "test_scenario_2",
    "auv_ray/TestScenario3-v0": "test_scenario_3",
    "auv_ray/TestScenario4-v0": "test_scenario_4",
    "auv_ray/HeadOn-v0": "head_on",
    "auv_ray/Crossing-v0": "crossing",
    "auv_ray/Crossing1-v0": "crossing_1",
}

ENTRY_POINT = "auv_ray.envs.auv_env:AUVEnv"


def register_envs() -> None:
    """Register every id of :data:`ENV_IDS` with Gymnasium (ids already registered are kept).

    No ``TimeLimit`` wrapper: the env truncates by itself, as part of its episode logic.
    """
    for env_id, scenario in ENV_IDS.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point=ENTRY_POINT, kwargs={"scenario": scenario})


register_envs()

_LAZY_EXPORTS = {
    "AUVEnv": "auv_ray.envs.auv_env",
    "Scene": "auv_ray.envs.scene",
    "default_config": "auv_ray.envs.config",
    "resolve_config": "auv_ray.envs.config",
    "ConfigKeyError": "auv_ray.envs.config",
    "ConfigValueError": "auv_ray.envs.config",
    "SCENARIOS": "auv_ray.envs.scenarios",
}

__all__ = ["ENTRY_POINT", "ENV_IDS", "register_envs", *_LAZY_EXPORTS]


def __getattr__(name: str) -> Any:
    if name in _LAZY_EXPORTS:
        return getattr(importlib.import_module(_LAZY_EXPORTS[name]), name)
    raise AttributeError(f"module 'auv_ray.envs' has no attribute {name!r}")
