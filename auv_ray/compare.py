"""Compare algorithms over a finished sweep: ``python -m auv_ray.compare RESULTS_DIR [--out DIR]``.

Reads every Tune trial under ``RESULTS_DIR`` (``progress.csv``/``params.json``, see
``auv_ray.interpret.tune_results``) and writes under ``--out``:

- ``learning_curves.png``, on a log env-step axis: the success of each trial's best checkpoint
  on the held-out episodes the sweep evaluates after training (Wilson intervals; one marker per
  trial at its env steps, one per algorithm pooled), with the published numbers as labelled
  references: Brudeli 2023 (DreamerV2, 76.8 % success after 1.3 M steps, 500 evaluation
  episodes) and Meyer et al. (PPO, 84–100 % success, static obstacles only), the papers' numbers,
  not this sweep's. Beside it the *training means* of path progress and episode return, one line
  per algorithm (mean across seeds on a common env-step grid, shaded min–max across seeds);
  training success is not drawn, since training episodes cut short can never succeed.
- ``comparison.md`` / ``comparison.json``: final numbers per algorithm and per trial (seed,
  iterations, env steps, wall time). Where the sweep evaluated its trials' best checkpoints on
  held-out seeds (``evaluation_episodes``), success, collision and return are those evaluations:
  rates pooled over all episodes of the algorithm's trials with Wilson intervals, the mean return
  with a t-interval over episodes. Otherwise they are the training metrics (each trial's last
  reported value, the env runners' running mean over their last episodes) with 95 % t-intervals
  across seeds. The tables say which numbers they show.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from auv_ray.evaluation.formatting import shown
from auv_ray.interpret.comparison import group_by_algorithm, label, markdown_report, summarise
from auv_ray.interpret.comparison_plots import plot_learning_curves
from auv_ray.interpret.tune_results import load_sweep


def run(results_dir: str | Path, out_dir: str | Path | None = None) -> dict:
    """The whole tool as a function; returns the JSON summary it writes."""
    results_dir = Path(results_dir)
    trials = load_sweep(results_dir)
    groups = group_by_algorithm(trials)
    out = Path(out_dir) if out_dir is not None else results_dir / "comparison"
    out.mkdir(parents=True, exist_ok=True)
    plot_learning_curves(
        groups,
        out / "learning_curves.png",
        f"{results_dir.name}: held-out evaluation and training means",
    )
    summary = summarise(groups)
    (out / "comparison.md").write_text(markdown_report(summary, results_dir))
    (out / "comparison.json").write_text(json.dumps(summary, indent=2, default=str))
    return summary


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m auv_ray.compare",
        description="Compare algorithms over a finished Tune sweep.",
    )
    parser.add_argument("results_dir", help="the sweep's results folder, e.g. results/seeds")
    parser.add_argument(
        "--out", default=None, help="output folder (default: RESULTS_DIR/comparison)"
    )
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        summary = run(args.results_dir, args.out)
    except (FileNotFoundError, ValueError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    out = Path(args.out) if args.out else Path(args.results_dir) / "comparison"
    for algorithm, entry in summary["algorithms"].items():
        numbers = entry.get("evaluation") or entry
        success = shown(
            numbers["success_rate"]["mean"],
            numbers["success_rate"]["ci95_low"],
            numbers["success_rate"]["ci95_high"],
            percent=True,
        )
        print(f"{algorithm}: {entry['n_trials']} trials, success {success} ({label(entry)})")
    print(f"report: {out / 'comparison.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
