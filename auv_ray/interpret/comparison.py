"""The comparison of algorithms over a finished sweep: final numbers per algorithm and per trial.

Where the sweep evaluated its trials' best checkpoints on held-out seeds
(``evaluation_episodes``), success, collision and return are those evaluations: rates pooled over
all episodes of the algorithm's trials with Wilson intervals, the mean return with a t-interval
over episodes. Otherwise they are the training metrics (each trial's last reported value, the env
runners' running mean over their last episodes) with 95 % t-intervals across seeds. The tables
say which numbers they show; the published numbers of the thesis and of Meyer et al. stand
beside them, labelled as such.
"""

from __future__ import annotations

import math
from collections import defaultdict
from pathlib import Path
from typing import Any

from auv_ray.evaluation.formatting import shown
from auv_ray.evaluation.stats import Estimate, mean_estimate
from auv_ray.evaluation.sweep_reports import TrialEvaluation, pooled_evaluation
from auv_ray.interpret.trial_numbers import EVALUATION, TRAINING, numbers_label, trial_numbers
from auv_ray.interpret.tune_results import TrialCurves

FINAL_METRICS = ("success_rate", "collision_rate", "episode_return")
RATE_METRICS = ("success_rate", "collision_rate")
PUBLISHED: dict[str, dict[str, Any]] = {
    "thesis_dreamerv2": {
        "label": "published: Brudeli 2023 DreamerV2 at 1.3 M steps",
        "success_rate": 0.768,
        "collision_rate": 0.224,
        "env_steps": 1_300_000,
    },
    "meyer_ppo": {
        "label": "published: Meyer et al. PPO, static obstacles",
        "success_rate_range": (0.84, 1.0),
    },
}


def group_by_algorithm(trials: list[TrialCurves]) -> dict[str, list[TrialCurves]]:
    groups: dict[str, list[TrialCurves]] = defaultdict(list)
    for trial in trials:
        groups[trial.algorithm].append(trial)
    return dict(sorted(groups.items()))


def summarise(groups: dict[str, list[TrialCurves]]) -> dict:
    """Per-algorithm final numbers with 95 % CIs across seeds, and per-trial rows (JSON-ready)."""
    algorithms = {}
    trial_rows = []
    for algorithm, trials in groups.items():
        entry: dict[str, Any] = {"n_trials": len(trials), "seeds": [t.seed for t in trials]}
        for metric in FINAL_METRICS + ("env_steps", "time_total_s"):
            entry[metric] = _across_seeds(metric, [t.final(metric) for t in trials])
        per_trial = [trial_numbers(t) for t in trials]  # each evaluation read once
        evaluations = [n.evaluation for n in per_trial if n.evaluation]
        entry["shown"] = EVALUATION if evaluations else TRAINING
        entry["evaluation"] = _evaluation_entry(evaluations) if evaluations else None
        algorithms[algorithm] = entry
        for t, numbers in zip(trials, per_trial, strict=True):
            trial_rows.append(
                {
                    "trial": t.name,
                    "algorithm": t.algorithm,
                    "seed": t.seed,
                    "iterations": t.n_iterations,
                    **{m: t.final(m) for m in FINAL_METRICS + ("env_steps", "time_total_s")},
                    "shown": numbers.source,
                    "label": numbers.label,
                    "numbers": {m: _stat(getattr(numbers, m)) for m in FINAL_METRICS},
                    "evaluation": (
                        _evaluation_entry([numbers.evaluation]) if numbers.evaluation else None
                    ),
                }
            )
    return {"algorithms": algorithms, "trials": trial_rows, "published": PUBLISHED}


def _across_seeds(metric: str, values: list[float]) -> dict:
    """Mean and 95 % Student-t interval across seeds; a rate's interval kept in [0, 1], a count's
    or a duration's above 0."""
    estimate = mean_estimate(values)
    low, high = estimate.ci_low, estimate.ci_high
    if metric in RATE_METRICS:
        low, high = (min(max(b, 0.0), 1.0) if math.isfinite(b) else b for b in (low, high))
    elif metric in ("env_steps", "time_total_s") and math.isfinite(low):
        low = max(low, 0.0)
    n = sum(math.isfinite(v) for v in values)
    return {"mean": estimate.value, "ci95_low": low, "ci95_high": high, "n": n}


def _stat(estimate: Estimate) -> dict:
    return {
        "mean": estimate.value,
        "ci95_low": estimate.ci_low,
        "ci95_high": estimate.ci_high,
        "n": estimate.n,
    }


def _evaluation_entry(evaluations: list[TrialEvaluation]) -> dict:
    """Pooled evaluation numbers of ``evaluations`` (one per trial), JSON-ready."""
    pooled = pooled_evaluation(evaluations)
    return {
        "n_trials": len(evaluations),
        "episodes": sum(e.episodes for e in evaluations),
        "first_seed": min(e.first_seed for e in evaluations),
        **{metric: _stat(estimate) for metric, estimate in pooled.items()},
    }


def _cell(stat: dict, *, percent: bool = False, digits: int = 1, of: int | None = None) -> str:
    return shown(
        stat["mean"],
        stat["ci95_low"],
        stat["ci95_high"],
        percent=percent,
        digits=digits,
        n=stat["n"],
        of=of,
    )


def label(entry: dict) -> str:
    """Which numbers an algorithm's row shows, with the episode count of an evaluation."""
    evaluation = entry.get("evaluation")
    return numbers_label(evaluation["episodes"] if evaluation else None)


def markdown_report(summary: dict, results_dir: Path) -> str:
    lines = [
        f"# Algorithm comparison: `{results_dir}`",
        "",
        "The column *numbers* says what success, collision and return are. "
        "*evaluation*: the sweep's seeded evaluation of each trial's best checkpoint on "
        "held-out episodes of the task as defined, pooled over all episodes of the algorithm's "
        "trials; brackets are 95 % Wilson intervals over episodes (rates) and a Student-t "
        "interval over episodes (return). *training means*: each trial's last reported training "
        "metrics (running means over the env runners' latest episodes); brackets are 95 % "
        "Student-t intervals across seeds (rates clipped to [0, 100] %); (n=k): only k seeds had "
        "finished an episode. Env steps and wall time are always the training run's.",
        "",
        "| algorithm | seeds | numbers | success rate | collision rate | episode return "
        "| env steps | wall time [s] |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for algorithm, entry in summary["algorithms"].items():
        numbers = entry.get("evaluation") or entry
        of = None if entry.get("evaluation") else entry["n_trials"]
        lines.append(
            f"| {algorithm} | {entry['n_trials']} | {label(entry)} | "
            f"{_cell(numbers['success_rate'], percent=True, of=of)} | "
            f"{_cell(numbers['collision_rate'], percent=True, of=of)} | "
            f"{_cell(numbers['episode_return'], of=of)} | "
            f"{_cell(entry['env_steps'], digits=0, of=entry['n_trials'])} | "
            f"{_cell(entry['time_total_s'], digits=0, of=entry['n_trials'])} |"
        )
    thesis = PUBLISHED["thesis_dreamerv2"]
    lines.append(
        f"| *published: Brudeli 2023 DreamerV2* | 1 | *500 evaluation episodes* | "
        f"*{shown(thesis['success_rate'], percent=True)}* | "
        f"*{shown(thesis['collision_rate'], percent=True)}* | – | *1.3 M* | – |"
    )
    lines.append(
        "| *published: Meyer et al. PPO (static obstacles)* | – | – | *84–100 %* | – | – | – | – |"
    )
    lines += [
        "",
        "Published rows are the papers' numbers (thesis: 500 evaluation episodes of one run), "
        "not this sweep's.",
        "",
        "## Trials",
        "",
        "| trial | algorithm | seed | iterations | env steps | wall time [s] | numbers | success "
        "| collisions | return |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for row in summary["trials"]:
        numbers = row["numbers"]
        lines.append(
            f"| {row['trial'][:60]} | {row['algorithm']} | {row['seed']} | {row['iterations']} | "
            f"{shown(row['env_steps'], digits=0)} | {shown(row['time_total_s'], digits=0)} | "
            f"{row['label']} | {_cell(numbers['success_rate'], percent=True)} | "
            f"{_cell(numbers['collision_rate'], percent=True)} | "
            f"{_cell(numbers['episode_return'])} |"
        )
    lines += ["", "![learning curves](learning_curves.png)", ""]
    return "\n".join(lines)
