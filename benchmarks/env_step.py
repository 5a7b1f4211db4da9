"""Environment speed: median step and reset, and the rangefinder against the brute-force oracle.

Plain script (``python benchmarks/env_step.py [--steps N] [--profile]``). It prints a Markdown
table. Timings on a shared machine are noisy, so every rangefinder number is also given as a ratio
against the shapely brute-force oracle measured in the same process, on the same scenes.

Targets (2 cores): MovingObstacles step <= 1.5 ms median (image + dense + rangefinder reward),
reset <= 15 ms, rangefinder >= 50x faster than the oracle.
"""

from __future__ import annotations

import argparse
import cProfile
import os
import pstats
import statistics
import time

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

import auv_ray.envs  # noqa: E402, F401  (registers the ids)
from auv_ray.envs._rangefinder_oracle import oracle_measure  # noqa: E402
from auv_ray.envs.rangefinder import Rangefinder  # noqa: E402

ENV_IDS = ("auv_ray/MovingObstacles-v0", "auv_ray/TestScenario2-v0")
TARGET_STEP_MS = 1.5
TARGET_RESET_MS = 15.0
TARGET_RANGEFINDER_SPEEDUP = 50.0


def _median_ms(samples_s: list[float]) -> float:
    return 1e3 * statistics.median(samples_s)


def time_env(env_id: str, n_steps: int, n_resets: int, seed: int = 0) -> dict:
    """Median reset and step times [ms]; steps follow the path at full thrust, as an agent would.

    The policy steers onto the look-ahead point (dense feature 4 = heading error / pi) with a
    little seeded noise, which keeps the vessel among the obstacles along the path.
    """
    env = gym.make(env_id)
    resets, steps, scenes = [], [], []
    env.reset(seed=seed)
    for k in range(n_resets):
        t0 = time.perf_counter()
        env.reset(seed=seed + k)
        resets.append(time.perf_counter() - t0)
    obs, _ = env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    action = np.array([1.0, 0.0], dtype=np.float32)
    while len(steps) < n_steps:
        steer = 3.0 * np.pi * float(obs["dense"][4]) + rng.normal(0.0, 0.3)
        action[1] = np.clip(steer, -1.0, 1.0)
        t0 = time.perf_counter()
        obs, _, terminated, truncated, _ = env.step(action)
        steps.append(time.perf_counter() - t0)
        if len(steps) % 25 == 0:
            scenes.append(env.unwrapped.scene)
        if terminated or truncated:
            obs, _ = env.reset(seed=seed + len(steps))
    env.close()
    return {"reset_ms": _median_ms(resets), "step_ms": _median_ms(steps), "scenes": scenes}


def obstacles_in_range(scene, range_m: float = 150.0) -> int:
    """Circles and hull vertices' vessels within ``range_m`` of the own vessel (for the table)."""
    p = np.asarray(scene.position_m)
    circles = np.hypot(*(scene.circle_centers_m - p).T) - scene.circle_radii_m <= range_m
    hulls = np.asarray(scene.vessel_hulls_m)
    vessels = (np.hypot(*(hulls - p).transpose(2, 0, 1)) <= range_m).any(axis=1)
    return int(circles.sum() + vessels.sum())


def time_rangefinder(scenes, repeats: int = 20, oracle_scenes: int = 12) -> dict[str, float]:
    """Median per-scene time of the rangefinder, and its speed-up over the shapely oracle.

    The speed-up is the median over scenes of oracle time / rangefinder time, each pair timed
    back to back on the same scene so that load changes on a shared machine cancel.
    """
    rf = Rangefinder()

    def fast_s(scene) -> float:
        t0 = time.perf_counter()
        for _ in range(repeats):
            rf.measure(scene)
        return (time.perf_counter() - t0) / repeats

    fast = [fast_s(scene) for scene in scenes]
    picked = [scenes[i] for i in np.linspace(0, len(scenes) - 1, oracle_scenes).astype(int)]
    slow, ratios, max_err_m = [], [], 0.0
    for scene in picked:
        before = fast_s(scene)
        t0 = time.perf_counter()
        oracle_measure(scene, rf.n_rays, rf.range_m, circles="shapely")
        slow.append(time.perf_counter() - t0)
        ratios.append(slow[-1] / (0.5 * (before + fast_s(scene))))
        exact = oracle_measure(scene, rf.n_rays, rf.range_m, circles="analytic")
        error_m = np.abs(rf.measure(scene).distances_m - exact.distances_m).max()
        max_err_m = max(max_err_m, float(error_m))
    return {
        "in_range": statistics.median(obstacles_in_range(s) for s in scenes),
        "rangefinder_ms": _median_ms(fast),
        "oracle_ms": _median_ms(slow),
        "speedup": statistics.median(ratios),
        "max_error_m": max_err_m,
    }


def profile_steps(env_id: str, n_steps: int) -> None:
    env = gym.make(env_id)
    env.reset(seed=0)
    profiler = cProfile.Profile()
    profiler.enable()
    for _ in range(n_steps):
        _, _, terminated, truncated, _ = env.step(np.array([1.0, 0.1], dtype=np.float32))
        if terminated or truncated:
            env.reset()
    profiler.disable()
    pstats.Stats(profiler).sort_stats("cumulative").print_stats(25)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000, help="env steps timed per id")
    parser.add_argument("--resets", type=int, default=50, help="resets timed per id")
    parser.add_argument("--profile", action="store_true", help="cProfile MovingObstacles steps")
    args = parser.parse_args()

    load_before = os.getloadavg()[0]
    rows = []
    for env_id in ENV_IDS:
        env_times = time_env(env_id, args.steps, args.resets)
        rf_times = time_rangefinder(env_times.pop("scenes"))
        rows.append((env_id, env_times, rf_times))

    print(
        "| Env | step median [ms] | reset median [ms] | obstacles in range (median) "
        "| rangefinder [ms] | shapely oracle [ms] | oracle / rangefinder | max error vs exact [m] |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for env_id, e, r in rows:
        print(
            f"| {env_id} | {e['step_ms']:.3f} | {e['reset_ms']:.2f} | {r['in_range']:.0f} "
            f"| {r['rangefinder_ms']:.3f} | {r['oracle_ms']:.1f} | {r['speedup']:.0f}x "
            f"| {r['max_error_m']:.1e} |"
        )
    mo = rows[0]
    print()
    print(
        f"Load average (1 min) {load_before:.1f} before, {os.getloadavg()[0]:.1f} after, on "
        f"{os.cpu_count()} CPUs: absolute times grow with load, the oracle ratio much less."
    )
    print(
        f"Targets (MovingObstacles): step {mo[1]['step_ms']:.3f} <= {TARGET_STEP_MS} ms "
        f"[{'met' if mo[1]['step_ms'] <= TARGET_STEP_MS else 'MISSED'}], "
        f"reset {mo[1]['reset_ms']:.2f} <= {TARGET_RESET_MS} ms "
        f"[{'met' if mo[1]['reset_ms'] <= TARGET_RESET_MS else 'MISSED'}], "
        f"rangefinder {mo[2]['speedup']:.0f}x >= {TARGET_RANGEFINDER_SPEEDUP:.0f}x "
        f"[{'met' if mo[2]['speedup'] >= TARGET_RANGEFINDER_SPEEDUP else 'MISSED'}]"
    )
    if args.profile:
        profile_steps(ENV_IDS[0], 500)


if __name__ == "__main__":
    main()
