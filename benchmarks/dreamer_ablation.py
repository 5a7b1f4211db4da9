"""Which settings let DreamerV2 learn the vessel tasks: arms side by side, one budget.

Every arm trains DreamerV2 (``small`` model, one process and one CPU per arm) on ``--task``:
``path_following`` (auv_ray/PathFollowing-v0, the 7 dense features) or ``moving_obstacles``
(auv_ray/MovingObstacles-v0, the flat vector observation PPO gets: dense + pooled rangefinder),
for the same number of env steps (prefill included) and the same training seeds, and is evaluated
greedily every ``--eval-every`` env steps on held-out seeds (``EVAL_SEED`` + i, never used in
training) on the task as defined (2000-step limit, −2000 return threshold), whatever the arm's
training episodes were. Per evaluation it logs, besides success and return:

* the actor's entropy per action dimension on replay states (−1.58 nats is a dimension pinned to
  a bound at ``min_std``: a saturated actor);
* the mean thrust fraction (a0 + 1)/2 of the greedy action on replay states whose heading error
  to the look-ahead point is small (|χ| < 45°) and large (|χ| > 90°).

Usage::

    python benchmarks/dreamer_ablation.py --out results/ablation --parallel 2          # all arms
    python benchmarks/dreamer_ablation.py --out results/ablation --arms current probe  # some
    python benchmarks/dreamer_ablation.py --out results/ablation --resume              # skip done
    python benchmarks/dreamer_ablation.py --out results/ablation --resume --widen-last  # stopped
    python benchmarks/dreamer_ablation.py --prefill-stats                                # data
    python benchmarks/dreamer_ablation.py --task moving_obstacles --out results/mo \\
        --arms retnorm-entropy1e-2 --seeds 0 1 --env-steps 49000 --wide-eval-at 11010 25010
    python benchmarks/dreamer_ablation.py --out results/ablation --summarize \\
        --results-dir benchmarks/results/dreamer_ablation                              # table + PNG

An arm-seed is done when ``<out>/<arm>/seed<k>/final.json`` records at least ``--env-steps``;
``--resume`` skips those. After every evaluation the arm-seed saves an exact checkpoint (replay
included) to ``<out>/<arm>/seed<k>/checkpoint``; a child that finds one goes on from it, so an
interrupted run, or a finished one given a larger ``--env-steps``, continues where it stopped.
Evaluations at the env steps listed in ``--wide-eval-at`` (and the last one) use
``--final-episodes`` episodes instead of ``--eval-episodes``.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path

import learning_common  # noqa: F401  (first: the process environment)
from ablation_arms import ARMS, ARMS_BY_NAME, TASKS
from ablation_report import summarize
from ablation_runner import prefill_statistics, run_arm, widen_last_evaluation
from learning_common import run_logged_children


# ---------------------------------------------------------------------- driver
def _finished(folder: Path, env_steps: int) -> bool:
    final = folder / "final.json"
    return final.exists() and json.loads(final.read_text())["env_steps"] >= env_steps


def _job(arm: str, seed: int, args) -> tuple[list[str], Path, str]:
    """One arm-seed's child command, its log (a resumed or widened run adds to it), its name."""
    cmd = [
        sys.executable,
        __file__,
        "--child",
        arm,
        str(seed),
        "--out",
        str(args.out),
        "--env-steps",
        str(args.env_steps),
        "--eval-every",
        str(args.eval_every),
        "--eval-episodes",
        str(args.eval_episodes),
        "--final-episodes",
        str(args.final_episodes),
        "--task",
        args.task,
        "--wide-eval-at",
        *map(str, args.wide_eval_at),
        *(["--widen-last"] if args.widen_last else []),
    ]
    return cmd, args.out / arm / f"seed{seed}" / "log.txt", f"{arm} seed {seed}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("results/dreamer_ablation"))
    parser.add_argument("--arms", nargs="*", choices=sorted(ARMS_BY_NAME), help="default: all")
    parser.add_argument("--seeds", type=int, nargs="*", default=[0])
    parser.add_argument("--env-steps", type=int, default=6000, help="per arm, prefill included")
    parser.add_argument("--eval-every", type=int, default=1000)
    parser.add_argument("--eval-episodes", type=int, default=5)
    parser.add_argument("--final-episodes", type=int, default=20)
    parser.add_argument("--task", choices=sorted(TASKS), default="path_following")
    parser.add_argument(
        "--wide-eval-at",
        type=int,
        nargs="*",
        default=[],
        help="env steps whose evaluation also uses --final-episodes episodes",
    )
    parser.add_argument("--parallel", type=int, default=2, help="arms trained at once")
    parser.add_argument("--resume", action="store_true", help="skip arm-seeds already finished")
    parser.add_argument(
        "--widen-last",
        action="store_true",
        help="re-evaluate each arm-seed's checkpoint on --final-episodes episodes, in place of "
        "its last curve row's evaluation (for runs stopped before --env-steps)",
    )
    parser.add_argument("--summarize", action="store_true")
    parser.add_argument("--prefill-stats", action="store_true", help="what prefill data holds")
    parser.add_argument("--results-dir", type=Path, help="where --summarize writes (default --out)")
    parser.add_argument("--child", nargs=2, metavar=("ARM", "SEED"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    logging.basicConfig(level=logging.WARNING)
    if args.child:
        child = widen_last_evaluation if args.widen_last else run_arm
        child(ARMS_BY_NAME[args.child[0]], int(args.child[1]), args)
        return
    if args.summarize:
        summarize(args)
        return
    if args.prefill_stats:
        prefill_statistics()
        return
    jobs = [
        (arm, seed)
        for arm in (args.arms or [a.name for a in ARMS])
        for seed in args.seeds
        if not (args.resume and _finished(args.out / arm / f"seed{seed}", args.env_steps))
    ]
    existing = [j for j in jobs if (args.out / j[0] / f"seed{j[1]}" / "final.json").exists()]
    if args.resume:
        existing = []  # unfinished or extended: their children go on from the checkpoint
    if existing:
        raise SystemExit(
            f"{len(existing)} arm-seeds already finished under {args.out}; "
            "pass --resume to skip them"
        )
    codes = run_logged_children([_job(arm, seed, args) for arm, seed in jobs], args.parallel)
    failed = [job for job, code in zip(jobs, codes, strict=True) if code]
    if failed:
        raise SystemExit(f"failed arm-seeds: {failed}")


if __name__ == "__main__":
    main()
