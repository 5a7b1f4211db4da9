"""Record what every shipped sweep resolves to, so that a change to a sweep file, a block or
the resolver that changes a trial's settings shows up in review.

Writes ``tests/experiments/shipped_sweep_plans.json``: for each sweep, budget and algorithm the
resolved experiment as ``sweep_plan.json`` records it. ``tests/experiments/test_sweep_plans.py``
fails, naming every changed key, when the files resolve to something else; rerun this script
when the difference is intended, and say why in the commit.

    python scripts/record_sweep_plans.py
"""

from __future__ import annotations

import json
from pathlib import Path

from auv_ray.experiments.recorded_plan import plan_record
from auv_ray.experiments.sweeps import SWEEP_DIR, available_sweeps, budgets_of, resolve_sweep

RECORD = Path(__file__).resolve().parents[1] / "tests" / "experiments" / "shipped_sweep_plans.json"


def shipped_plans() -> dict[str, dict]:
    """``{"<sweep>[<budget>].<algorithm>": plan record}`` of every shipped sweep file."""
    plans = {}
    for name in available_sweeps(SWEEP_DIR):
        for budget in budgets_of(name, SWEEP_DIR):
            for exp in resolve_sweep(name, budget, sweep_dir=SWEEP_DIR).experiments:
                plans[f"{name}[{budget}].{exp.algorithm}"] = plan_record(exp)
    return plans


def main() -> None:
    RECORD.write_text(json.dumps(shipped_plans(), indent=1, sort_keys=True) + "\n")
    print(f"wrote {RECORD}")


if __name__ == "__main__":
    main()
