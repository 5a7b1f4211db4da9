"""Does the look-ahead point on the path tangent stop corner cutting? The LOS controller, measured.

The scripted line-of-sight controller of ``auv_ray.interpret.scripted_drivers.follow`` (full
thrust, course steered toward the look-ahead point) drives the held-out episodes (seeds
``EVAL_SEED`` + i, the task as defined) of PathFollowing-v0 and MovingObstacles-v0 once with each
look-ahead mode (env config ``lookahead_mode``: ``path``, the thesis's point on the path Δ ahead
of the nearest point; ``tangent``, the point Δ ahead on the path tangent). Per env and mode it
reports success, collisions, return and the mean |cross-track error| over all steps and over the
steps within 100 m (arclength) of a path corner (``auv_ray.envs.path.Path.corner_arclengths``),
each with its 95 % interval, as ``los.csv`` and ``los.md`` under ``--out``.

``--agents DIR`` does the same for trained agents: the episode files that ``sample_efficiency.py``
writes at each milestone (``DIR/<algo>_<mode>[_on_<env>]_seed<k>_<steps>.csv``, ``<mode>`` the
look-ahead mode it trained and was evaluated in), every seed's episodes at the last
milestone pooled per algorithm, mode and env, as ``agents.csv`` and ``agents.md`` under ``--out``.

Usage::

    python benchmarks/corner_cutting.py --episodes 100 --out benchmarks/results/corner_cutting
    python benchmarks/corner_cutting.py --agents benchmarks/results/corner_cutting/episodes \\
        --out benchmarks/results/corner_cutting
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import re
from pathlib import Path

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")

import numpy as np  # noqa: E402
from learning_common import EVAL_SEED, read_episodes  # noqa: E402  (held-out seeds)

ENVS = ("auv_ray/PathFollowing-v0", "auv_ray/MovingObstacles-v0")
MODES = ("path", "tangent")
COLUMNS = (
    "algorithm",
    "seeds",
    "env_steps",
    "env",
    "lookahead_mode",
    "episodes",
    "success_rate",
    "success_ci_low",
    "success_ci_high",
    "collision_rate",
    "return_mean",
    "cte_m_mean",
    "cte_m_ci_low",
    "cte_m_ci_high",
    "cte_near_corners_m_mean",
    "cte_near_corners_m_ci_low",
    "cte_near_corners_m_ci_high",
    "episodes_near_corners",
)


def los_outcomes(env_id: str, mode: str, episodes: int) -> list:
    """The LOS controller's ``EpisodeOutcome`` on the held-out seeds, in look-ahead ``mode``."""
    from auv_ray.envs.episode_metrics import EpisodeTally
    from auv_ray.experiments.environments import create_env
    from auv_ray.interpret.scripted_drivers import follow

    # the vector observation: no image to draw, the controller reads the env's own state
    config = {"lookahead_mode": mode, "observation": {"image": False, "vector": True}}
    env = create_env(env_id, config)
    outcomes = []
    for seed in range(EVAL_SEED, EVAL_SEED + episodes):
        _, info = env.reset(seed=seed)
        tally = EpisodeTally()
        done = False
        while not done:
            action = follow(
                info["state"],
                env.scene.velocity_ned_mps,
                env.navigation.lookahead_unit_ned,
                env.rangefinder_reading,
                tally.steps,
            )
            _, reward, terminated, truncated, info = env.step(action)
            tally.add_step(info, float(reward))
            done = terminated or truncated
        outcomes.append(tally.outcome())
    env.close()
    return outcomes


#: ``<algo>_<mode>[_on_<env name>]_seed<k>_<env steps>.csv``, as sample_efficiency.py names them.
EPISODES_FILE = re.compile(
    r"(?P<algo>[a-z0-9]+)_(?P<mode>path|tangent)(?:_on_(?P<env>[A-Za-z]+-v\d+))?"
    r"_seed(?P<seed>\d+)_(?P<steps>\d+)\.csv"
)


def agent_outcomes(folder: Path, trained_env: str) -> dict[tuple[str, str, str], dict]:
    """(algorithm, env id, mode) → the seeds, their last milestone and its episodes' outcomes
    read from ``folder`` (episodes without ``_on_<env>`` ran on ``trained_env``)."""
    files: dict[tuple[str, str, str], dict[int, tuple[int, Path]]] = {}
    for path in sorted(folder.glob("*.csv")):
        match = EPISODES_FILE.fullmatch(path.name)
        if match is None:
            raise SystemExit(f"{path}: not an episodes file (<algo>_<mode>_seed<k>_<steps>.csv)")
        env_id = f"auv_ray/{match['env']}" if match["env"] else trained_env
        seeds = files.setdefault((match["algo"], env_id, match["mode"]), {})
        steps, seed = int(match["steps"]), int(match["seed"])
        if steps >= seeds.get(seed, (-1, path))[0]:
            seeds[seed] = (steps, path)
    groups = {}
    for key, seeds in files.items():
        outcomes = [o for _, path in seeds.values() for o in read_episodes(path)]
        steps = sorted({steps for steps, _ in seeds.values()})
        groups[key] = {"seeds": sorted(seeds), "env_steps": steps, "outcomes": outcomes}
    return groups


def summarize(env_id: str, mode: str, outcomes: list) -> dict:
    from auv_ray.evaluation.stats import mean_estimate, rate_estimate

    success = rate_estimate([o.success for o in outcomes])
    cte = mean_estimate([o.mean_cross_track_error_m for o in outcomes])
    corners = mean_estimate([o.mean_cross_track_error_near_corners_m for o in outcomes])
    return {
        "algorithm": "los",
        "seeds": "",
        "env_steps": "",
        "env": env_id,
        "lookahead_mode": mode,
        "episodes": len(outcomes),
        "success_rate": success.value,
        "success_ci_low": success.ci_low,
        "success_ci_high": success.ci_high,
        "collision_rate": float(np.mean([o.collision for o in outcomes])),
        "return_mean": float(np.mean([o.episode_return for o in outcomes])),
        "cte_m_mean": cte.value,
        "cte_m_ci_low": cte.ci_low,
        "cte_m_ci_high": cte.ci_high,
        "cte_near_corners_m_mean": corners.value,
        "cte_near_corners_m_ci_low": corners.ci_low,
        "cte_near_corners_m_ci_high": corners.ci_high,
        "episodes_near_corners": corners.n,
    }


def markdown(rows: list[dict]) -> str:
    lines = [
        "| algorithm | env | look-ahead | success [95 % CI] | collisions | return "
        "| mean abs. CTE [m] | within 100 m of a corner [m] | change near corners |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    base = {(row["algorithm"], row["env"]): row for row in rows if row["lookahead_mode"] == "path"}
    for row in rows:
        reference = base[row["algorithm"], row["env"]]["cte_near_corners_m_mean"]
        change = row["cte_near_corners_m_mean"] / reference - 1.0
        lines.append(
            f"| {row['algorithm']} | {row['env'].split('/')[-1]} | {row['lookahead_mode']} "
            f"| {100 * row['success_rate']:.0f} % [{100 * row['success_ci_low']:.0f}, "
            f"{100 * row['success_ci_high']:.0f}] | {100 * row['collision_rate']:.0f} % "
            f"| {row['return_mean']:+.0f} | {_interval(row, 'cte_m')} "
            f"| {_interval(row, 'cte_near_corners_m')} "
            f"| {'–' if row['lookahead_mode'] == 'path' else f'{100 * change:+.0f} %'} |"
        )
    return "\n".join(lines) + "\n"


def _interval(row: dict, stem: str) -> str:
    mean, low, high = row[f"{stem}_mean"], row[f"{stem}_ci_low"], row[f"{stem}_ci_high"]
    if not math.isfinite(low):
        return f"{mean:.1f}"
    return f"{mean:.1f} [{low:.1f}, {high:.1f}]"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--out", type=Path, default=Path("benchmarks/results/corner_cutting"))
    parser.add_argument("--agents", type=Path, help="folder of trained agents' episode files")
    parser.add_argument(
        "--trained-env", default=ENVS[1], help="the env the agents trained on (--agents)"
    )
    args = parser.parse_args()
    if args.agents is None:
        name = "los"
        rows = [
            summarize(env_id, mode, los_outcomes(env_id, mode, args.episodes))
            for env_id in ENVS
            for mode in MODES
        ]
    else:
        name = "agents"
        rows = []
        for (algo, env_id, mode), group in sorted(
            agent_outcomes(args.agents, args.trained_env).items()
        ):
            row = summarize(env_id, mode, group["outcomes"])
            row["algorithm"] = algo
            row["seeds"] = " ".join(str(s) for s in group["seeds"])
            row["env_steps"] = " ".join(str(s) for s in group["env_steps"])
            rows.append(row)
    args.out.mkdir(parents=True, exist_ok=True)
    with (args.out / f"{name}.csv").open("w", newline="") as handle:
        writer = csv.DictWriter(handle, COLUMNS)
        writer.writeheader()
        writer.writerows(rows)
    table = markdown(rows)
    (args.out / f"{name}.md").write_text(table)
    print(table)


if __name__ == "__main__":
    main()
