"""``python -m auv_ray.tune --sweep NAME``: run a sweep of ``tune_configs/`` with Ray Tune.

Examples::

    python -m auv_ray.tune --sweep seeds --budget quick          # the main job, local Ray
    python -m auv_ray.tune --sweep seeds --dry-run               # list trials and resources
    python -m auv_ray.tune --sweep seeds --resume                # continue an interrupted run
    python -m auv_ray.tune --sweep seeds --budget full --address 10.0.0.5:6379 \\
        --storage-path s3://bucket/auv_ray/seeds                 # on a cluster

Results go to ``<storage-path>/<algorithm>/<trial>/`` (``progress.csv``, ``result.json``,
TensorBoard events, ``params.json``, ``checkpoint_*``). Ctrl-C (SIGINT) or SIGTERM stops the
sweep after saving the experiment state; ``--resume`` continues it.
"""

from __future__ import annotations

import argparse
import logging
import os
import shlex
import signal
import sys
from collections.abc import Sequence

from auv_ray import __version__
from auv_ray.experiments.storage import check_storage
from auv_ray.experiments.sweeps import (
    ALGORITHMS,
    BUDGETS,
    SweepConfigError,
    SweepPlan,
    available_sweeps,
)
from auv_ray.experiments.tracking import WANDB_MODES

EXIT_INTERRUPTED = 130
logger = logging.getLogger("auv_ray.tune")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m auv_ray.tune",
        description="Run a DreamerV2/PPO sweep defined in tune_configs/ with Ray Tune.",
        epilog="Watch a run with: tensorboard --logdir results/<sweep>",
    )
    parser.add_argument("--version", action="version", version=f"auv_ray {__version__}")
    parser.add_argument(
        "--sweep",
        required=True,
        help=f"sweep name, looked up in ./tune_configs/ then in the installed sweeps "
        f"({', '.join(available_sweeps())}), or a path to a YAML file",
    )
    parser.add_argument(
        "--budget",
        choices=BUDGETS,
        default="quick",
        help="quick: CPU-sized, 15-45 min on a 2-core laptop; full: thesis scale (GPUs, clusters)",
    )
    parser.add_argument(
        "--algo",
        choices=ALGORITHMS,
        action="append",
        help="run only this algorithm of the sweep (repeat for several; default: all)",
    )
    parser.add_argument(
        "--seeds", type=int, help="number of seeds (0..N-1), overriding the sweep file"
    )
    parser.add_argument(
        "--num-env-runners",
        type=int,
        help="remote EnvRunner actors per trial (0 = sample in the trial's own process)",
    )
    parser.add_argument(
        "--max-concurrent-trials",
        type=int,
        help="trials of one algorithm running at once (default: as many as the CPUs fit)",
    )
    parser.add_argument(
        "--storage-path",
        help="results directory or URI shared by all nodes (default: ./results/<sweep>)",
    )
    parser.add_argument(
        "--address",
        help="join the Ray cluster at HOST:PORT (or $RAY_ADDRESS); default: start a local Ray",
    )
    parser.add_argument(
        "--resume",
        action="store_true",
        help="continue an interrupted sweep from its saved state; finished trials are not redone "
        "(refused when the sweep resolves to another plan than the one recorded)",
    )
    parser.add_argument(
        "--wandb",
        choices=WANDB_MODES,
        default="disabled",
        help="Weights & Biases logging; offline needs no network or key (upload later: wandb sync)",
    )
    parser.add_argument(
        "--dry-run",
        action="store_true",
        help="print the resolved trials and resources and exit without starting Ray",
    )
    return parser


def _sigterm_like_ctrl_c(signum, frame) -> None:
    """SIGTERM handler: Tune saves the experiment state and stops (SIGUSR1 is Tune's stop)."""
    logger.warning("SIGTERM received: stopping the sweep after saving its state")
    if signal.getsignal(signal.SIGUSR1) in (signal.SIG_DFL, None):
        raise KeyboardInterrupt  # Tune is not running yet: nothing to save
    os.kill(os.getpid(), signal.SIGUSR1)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the process exit code (0 done, 1 failed trials, 130 interrupted)."""
    given = list(sys.argv[1:] if argv is None else argv)
    args = build_parser().parse_args(given)
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    from auv_ray.experiments import cluster, recorded_plan, sweeps, value_checks
    from auv_ray.experiments.threads import torch_threads

    try:
        torch_threads()  # a bad $AUV_RAY_TORCH_THREADS fails here, not in every worker
    except ValueError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    try:
        plan = sweeps.resolve_sweep(
            args.sweep,
            args.budget,
            algorithms=args.algo,
            num_seeds=args.seeds,
            num_env_runners=args.num_env_runners,
            max_concurrent_trials=args.max_concurrent_trials,
            storage_path=args.storage_path,
        )
        # Before Ray starts or anything is written: a bad value or path fails in one line.
        value_checks.check_plan(plan)
        if args.resume:  # the recorded plan goes on, or nothing does
            recorded_plan.check_resume(plan)
        if not args.dry_run:
            check_storage(plan.storage_path)
    except SweepConfigError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    address = cluster.resolve_address(args.address)

    from auv_ray.experiments import runner

    if args.dry_run:
        try:
            print(runner.describe(plan, cpus_available=None if address else os.cpu_count()))
        except SweepConfigError as error:
            print(f"error: {error}", file=sys.stderr)
            return 2
        return 0

    return _run(plan, args, address, given)


def _run(plan: SweepPlan, args: argparse.Namespace, address: str | None, given: list[str]) -> int:
    """Start or join Ray, run every experiment of ``plan``, report; returns the exit code."""
    from auv_ray.evaluation.sweep_evaluation import evaluate_experiment
    from auv_ray.experiments import cluster, runner
    from auv_ray.experiments.tracking import prepare_wandb_environment

    prepare_wandb_environment(args.wandb)
    runner.configure_tune_output()
    try:
        resources = cluster.start_ray(address)
    except cluster.ClusterUnreachableError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return EXIT_INTERRUPTED
    # After ray.init, which installs its own SIGTERM handler (it aborts the driver).
    previous_handler = signal.signal(signal.SIGTERM, _sigterm_like_ctrl_c)
    outcomes = []
    interrupted = False
    try:
        for exp in plan.experiments:
            outcome = runner.run_experiment(
                plan,
                exp,
                resume=args.resume,
                wandb_mode=args.wandb,
                cpus_available=resources.get("CPU", 1.0),
            )
            outcomes.append(outcome)
            if outcome.interrupted:
                interrupted = True
                break
            for report in evaluate_experiment(plan, exp):
                print(f"evaluation report: {report / 'summary.md'}")
    except (SweepConfigError, FileExistsError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        interrupted = True
    finally:
        import ray

        ray.shutdown()
        signal.signal(signal.SIGTERM, previous_handler)
    if interrupted:
        print(
            "interrupted; continue with: python -m auv_ray.tune "
            + shlex.join([a for a in given if a != "--resume"] + ["--resume"]),
            file=sys.stderr,
        )
        return EXIT_INTERRUPTED
    _print_summary(plan, outcomes)
    return 1 if any(o.num_errors for o in outcomes) else 0


def _print_summary(plan: SweepPlan, outcomes: list) -> None:
    """The closing summary (trial table, next commands), also written to <storage>/summary.md."""
    from auv_ray.interpret.sweep_summary import summary_markdown, write_summary

    status = [
        f"{o.algorithm}: {o.num_finished}/{o.num_trials} trials finished"
        f"{f', {o.num_errors} failed' if o.num_errors else ''}, results in {o.path}  "
        for o in outcomes
    ]
    markdown = summary_markdown(
        plan.name, plan.budget, plan.storage_path, {o.algorithm: o.path for o in outcomes}, status
    )
    print(markdown)
    written = write_summary(plan.storage_path, markdown)
    if written is not None:
        print(f"this summary: {written}")


if __name__ == "__main__":
    sys.exit(main())
