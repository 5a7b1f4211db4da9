"""``python -m auv_ray.evaluate --checkpoint PATH``: evaluate trained policies from checkpoints.

PATH is an RLlib algorithm checkpoint, a Tune trial folder (its best checkpoint by success
rate) or a sweep folder such as ``results/seeds`` (the best trial of each algorithm, or every
trial with ``--trials all``). Episode ``i`` uses seed ``S + i``; actions are deterministic, so
the same seed gives the same ``metrics.json``. Episodes run the task as defined: episode limits
the checkpoint was trained with (``max_episode_steps``, ``min_cumulative_reward``) are removed,
and the report says so. Output per checkpoint: ``metrics.json``, ``episodes.csv``, ``summary.md``
and ``trajectories/episode_*.png``. On a terminal a progress bar follows the episodes with the
running success rate; when stdout is not a terminal nothing but the results is printed.
"""

from __future__ import annotations

import argparse
import json
import logging
import re
import sys
from collections.abc import Sequence
from pathlib import Path


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m auv_ray.evaluate",
        description="Evaluate PPO/DreamerV2 policies from RLlib checkpoints on seeded episodes.",
    )
    parser.add_argument(
        "--checkpoint",
        required=True,
        help="an RLlib checkpoint, a Tune trial folder, or a sweep folder (e.g. results/seeds)",
    )
    parser.add_argument("--env", help="Gymnasium id to evaluate on (default: the training env)")
    parser.add_argument(
        "--episodes", type=int, default=500, help="number of episodes (default 500)"
    )
    parser.add_argument("--seed", type=int, default=0, help="episode i uses seed SEED + i")
    parser.add_argument(
        "--out",
        default="outputs/evaluation",
        help="report folder (one subfolder per checkpoint when several are evaluated)",
    )
    parser.add_argument(
        "--render", type=int, default=4, help="trajectory pictures of the first N episodes"
    )
    parser.add_argument(
        "--trials",
        choices=("best", "all"),
        default="best",
        help="for a sweep folder: the best trial of each algorithm, or all trials",
    )
    parser.add_argument(
        "--workers", type=int, help="parallel episode workers (default: up to 4 CPUs)"
    )
    return parser


class _Progress:
    """A bar over the episodes with the running success rate, on a terminal only."""

    def __init__(self, total: int, name: str):
        self.shown = sys.stdout.isatty()
        self.successes = self.done = 0
        self.bar = None
        if self.shown:
            from tqdm import tqdm

            self.bar = tqdm(total=total, desc=name, unit="episode", leave=False, file=sys.stderr)

    def update(self, records) -> None:
        self.done += len(records)
        self.successes += sum(bool(r.outcome.success) for r in records)
        if self.bar is not None:
            self.bar.update(len(records))
            self.bar.set_postfix_str(f"success {100 * self.successes / self.done:.0f} %")

    def __enter__(self) -> _Progress:
        return self

    def __exit__(self, *exc) -> None:
        if self.bar is not None:
            self.bar.close()


def _subdir(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.=-]", "-", name) or "checkpoint"


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
    from auv_ray.evaluation.checkpoints import CheckpointNotFoundError, find_checkpoints
    from auv_ray.evaluation.evaluator import evaluate_checkpoint

    try:
        checkpoints = find_checkpoints(args.checkpoint, trials=args.trials)
    except CheckpointNotFoundError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    out = Path(args.out)
    for info in checkpoints:
        target = out / _subdir(info.trial or info.path.name) if len(checkpoints) > 1 else out
        with _Progress(args.episodes, f"{info.algorithm} {info.trial or info.path.name}") as bar:
            try:
                result = evaluate_checkpoint(
                    info,
                    target,
                    episodes=args.episodes,
                    seed=args.seed,
                    env_id=args.env,
                    render=args.render,
                    num_workers=args.workers,
                    on_episodes=bar.update if bar.shown else None,
                )
            except ValueError as error:
                print(f"error: {error}", file=sys.stderr)
                return 2
        m = result.metrics
        print(
            f"{info.algorithm} {info.trial or info.path}: success "
            f"{100 * m['success_rate'].value:.1f} % [{100 * m['success_rate'].ci_low:.1f}, "
            f"{100 * m['success_rate'].ci_high:.1f}], collision "
            f"{100 * m['collision_rate'].value:.1f} %, return {m['episode_return_mean'].value:.1f}"
            f" -> {result.out_dir}"
        )
        if result.removed_training_episode_limits:
            print(
                "  on the task as defined; removed the training-only episode limits "
                f"{json.dumps(result.removed_training_episode_limits, sort_keys=True)}"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
