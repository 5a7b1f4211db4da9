"""Median wall time of AUVEnv.reset() and AUVEnv.step(), and of each part of a step.

    python benchmarks/env_core.py [--steps 2000] [--resets 50]

Timings on a shared machine are noisy: each figure is a median over many calls, and the parts are
also shown as a share of the measured step, which is stable across loads. The step budget is
1.5 ms for the default observation (dense + image).
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

import numpy as np  # noqa: E402

from auv_ray.envs import dynamics  # noqa: E402
from auv_ray.envs.auv_env import AUVEnv  # noqa: E402
from auv_ray.envs.navigation import dense_features, navigate  # noqa: E402
from auv_ray.envs.rangefinder import hull_overlap  # noqa: E402
from auv_ray.envs.reward import los_colav_reward  # noqa: E402

MODES = {
    "dense+image (default)": {},
    "dense+image+lidar": {"observation": {"lidar": True}},
    "dense only": {"observation": {"image": False}},
    "vector (PPO)": {"observation": {"vector": True}},
}


def _median_ms(fn, n: int) -> float:
    times = []
    for _ in range(n):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return 1e3 * statistics.median(times)


def _time_env(scenario: str, config: dict, n_steps: int, n_resets: int) -> tuple[float, float]:
    env = AUVEnv(scenario, config=config)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1.0, 1.0, size=(n_steps, 2)).astype(np.float32)
    actions[:, 0] = 1.0
    step_times = []
    for action in actions:
        start = time.perf_counter()
        _, _, terminated, truncated, _ = env.step(action)
        step_times.append(time.perf_counter() - start)
        if terminated or truncated:
            env.reset()
    reset_ms = _median_ms(env.reset, n_resets)
    return reset_ms, 1e3 * statistics.median(step_times)


def _time_parts(n: int) -> dict[str, float]:
    env = AUVEnv("moving_obstacles")
    env.reset(seed=0)
    for _ in range(30):
        env.step(np.array([1.0, 0.1], dtype=np.float32))
    action = np.array([1.0, 0.1], dtype=np.float32)
    tau = dynamics.generalized_force(*dynamics.allocate_thrust(*dynamics.action_to_command(action)))
    state = env._state.copy()
    scene = env._build_scene()
    reading = env._rangefinder.measure(scene)
    navigation = navigate(env._scenario.path, scene.position_m, scene.heading_rad, 150.0)
    env._observation()
    image_renderer = env._image_renderer
    return {
        "dynamics (RK4, 40 substeps)": _median_ms(lambda: dynamics.step_state(state, tau), n),
        "scene snapshot": _median_ms(env._build_scene, n),
        "rangefinder": _median_ms(lambda: env._rangefinder.measure(scene), n),
        "hull overlap": _median_ms(lambda: hull_overlap(scene), n),
        "navigation (projection)": _median_ms(
            lambda: navigate(env._scenario.path, scene.position_m, scene.heading_rad, 150.0), n
        ),
        "dense features": _median_ms(lambda: dense_features(navigation, state), n),
        "ego image": _median_ms(lambda: image_renderer.render(scene), n),
        "reward": _median_ms(
            lambda: los_colav_reward(
                env._reward_params,
                scene.velocity_ned_mps,
                navigation.lookahead_unit_ned,
                env._rangefinder.ray_angles_body_rad,
                reading,
                False,
                False,
            ),
            n,
        ),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--resets", type=int, default=50)
    args = parser.parse_args()

    print(f"{'scenario':<18} {'observation':<24} {'reset [ms]':>10} {'step [ms]':>10}")
    default_step_ms = None
    for scenario in ("moving_obstacles", "test_scenario_2"):
        for mode, config in MODES.items():
            reset_ms, step_ms = _time_env(scenario, config, args.steps, args.resets)
            if default_step_ms is None:
                default_step_ms = step_ms
            print(f"{scenario:<18} {mode:<24} {reset_ms:>10.2f} {step_ms:>10.3f}")

    print(f"\nparts of a moving_obstacles step (median of {args.steps} calls each)")
    parts = _time_parts(args.steps)
    for name, ms in parts.items():
        print(f"  {name:<30} {ms:>8.3f} ms  {100.0 * ms / default_step_ms:>5.1f} % of the step")
    print(f"  {'sum of parts':<30} {sum(parts.values()):>8.3f} ms")
    print(
        f"\ndefault step {default_step_ms:.3f} ms = {default_step_ms / 1.5:.2f} x the 1.5 ms budget"
    )


if __name__ == "__main__":
    main()
