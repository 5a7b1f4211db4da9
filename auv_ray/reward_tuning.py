"""Tune the reward on recorded trajectories: ``python -m auv_ray.reward_tuning RECORDINGS...``.

Recomputes every recording's rewards under the chosen parameters (the recording's own by default,
or ``--preset NAME`` and ``--set key=value``) without re-simulating, classifies each trajectory from
its states (thesis Table 3.3; rule in ``auv_ray.interpret.trajectory_classes``), plots cumulative
reward per trajectory (thesis Fig. 3.5 style) and checks the return ordering of eq. 3.16,
naming the violating pairs. Writes ``reward_tuning.md``, ``reward_tuning.json`` and
``cumulative_rewards.png`` under ``--out``. Arguments may be files or folders of ``.npz`` files;
with none, the recordings shipped in ``auv_ray/data/recordings`` are used.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import asdict
from pathlib import Path

from auv_ray.interpret.recording import load_recording
from auv_ray.interpret.reward_ordering import check_ordering
from auv_ray.interpret.reward_replay import parse_overrides
from auv_ray.interpret.reward_tuning_report import (
    SHIPPED_RECORDINGS_DIR,
    evaluate_recordings,
    find_recordings,
    markdown_report,
    ordering_finding,
    plot_cumulative_rewards,
    returns_by_class,
)
from auv_ray.interpret.trajectory_classes import ClassificationRule

__all__ = ["SHIPPED_RECORDINGS_DIR", "build_parser", "main", "run"]


def run(
    recording_paths: list[str],
    preset: str | None = None,
    assignments: list[str] | None = None,
    out_dir: str | Path = "outputs/reward_tuning",
    rule: ClassificationRule | None = None,
    approx_rel_tol: float = 0.5,
) -> dict:
    """The whole tool as a function; returns the JSON report it writes."""
    rule = rule or ClassificationRule()
    overrides = parse_overrides(assignments or [])
    files = find_recordings(recording_paths)
    recordings = [(path, load_recording(path)) for path in files]
    results, params = evaluate_recordings(recordings, preset, overrides, rule)
    checks = check_ordering(returns_by_class(results), approx_rel_tol=approx_rel_tol)
    if preset is not None:
        params_label = f"preset `{preset}`"
    else:
        params_label = "each recording's own recorded parameters"
    if overrides:
        params_label += " with " + ", ".join(f"`{k}={v:g}`" for k, v in overrides.items())
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    plot_cumulative_rewards(
        results,
        f"Cumulative reward per trajectory ({params_label.replace('`', '')})",
        out / "cumulative_rewards.png",
    )
    (out / "reward_tuning.md").write_text(
        markdown_report(results, checks, params, params_label, rule)
    )
    report = {
        "params": params,
        "params_label": params_label,
        "rule": rule.as_dict(),
        "approx_rel_tol": approx_rel_tol,
        "ordering_holds": not any(c.status == "violated" for c in checks),
        "violations": [c.label for c in checks if c.status == "violated"],
        "finding": ordering_finding(checks, results),
        "checks": [c.as_dict() for c in checks],
        "trajectories": [
            {k: v for k, v in asdict(r).items() if k != "cumulative_reward"} for r in results
        ],
    }
    (out / "reward_tuning.json").write_text(json.dumps(report, indent=2))
    return report


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m auv_ray.reward_tuning",
        description="Recompute rewards of recorded trajectories and check thesis eq. 3.16.",
    )
    parser.add_argument(
        "recordings",
        nargs="*",
        help="recording .npz files or folders (default: the shipped recordings)",
    )
    parser.add_argument(
        "--preset",
        default=None,
        help="reward preset to evaluate (default: each recording's own parameters)",
    )
    parser.add_argument(
        "--set",
        dest="assignments",
        action="extend",
        nargs="+",
        default=[],
        metavar="KEY=VALUE",
        help="override reward parameters, e.g. --set gamma_x=0.2 lambda_=0.6",
    )
    parser.add_argument("--out", default="outputs/reward_tuning", help="output folder")
    parser.add_argument(
        "--approx-rel-tol",
        type=float,
        default=0.5,
        help="relative tolerance of R(circle) ≈ R(still)",
    )
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        report = run(
            args.recordings,
            args.preset,
            args.assignments,
            args.out,
            approx_rel_tol=args.approx_rel_tol,
        )
    except (FileNotFoundError, ValueError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    print(f"{report['finding']}. Report: {Path(args.out) / 'reward_tuning.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
