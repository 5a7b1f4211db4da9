"""The closing summary of a sweep: what each trial reached, and the commands to run next.

One row per trial of every experiment folder: env steps, success, collision and return, and the
best checkpoint (by the success rate recorded with it). Success, collision and return are the
sweep's evaluation on held-out seeds where it made one (rates with 95 % Wilson intervals over
episodes), else the trial's last training means; the row says which. The same Markdown is
printed at the end of ``python -m auv_ray.tune`` and written to ``<storage>/summary.md``.
"""

from __future__ import annotations

import shlex
from collections.abc import Mapping
from pathlib import Path

from auv_ray.evaluation.checkpoints import CheckpointNotFoundError, best_checkpoint_path
from auv_ray.evaluation.formatting import shown, shown_estimate
from auv_ray.interpret.trial_numbers import trial_numbers
from auv_ray.interpret.tune_results import TrialCurves, load_sweep

SUMMARY_FILE = "summary.md"
COLUMNS = (
    "algorithm",
    "seed",
    "env steps",
    "success",
    "collision",
    "return",
    "numbers",
    "best checkpoint",
)


def shown_path(path: Path | str) -> str:
    """``path`` relative to the working directory when inside it (shorter commands), else as
    given."""
    if "://" in str(path):  # a URI stays as given
        return str(path)
    path = Path(path)
    try:
        return str(path.resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)


def trial_row(trial: TrialCurves) -> list[str]:
    """The table row of one trial (see :data:`COLUMNS`)."""
    try:
        checkpoint = shown_path(best_checkpoint_path(trial.path)[0])
    except CheckpointNotFoundError:
        checkpoint = "–"
    numbers = trial_numbers(trial)
    seed = "–" if trial.seed is None else str(trial.seed)
    return [
        trial.algorithm,
        seed,
        shown(trial.final("env_steps"), digits=0),
        shown_estimate(numbers.success_rate, percent=True, digits=0),
        shown_estimate(numbers.collision_rate, percent=True, digits=0),
        shown(numbers.episode_return.value),
        numbers.label,
        checkpoint,
    ]


def next_commands(storage_path: str) -> list[str]:
    """The commands a user runs after a sweep, each with what it gives."""
    where = shlex.quote(shown_path(storage_path))
    commands = [
        (
            f"python -m auv_ray.evaluate --checkpoint {where} --episodes 500",
            "the best trial of each algorithm on 500 held-out episodes",
        ),
        (
            f"python -m auv_ray.compare {where}",
            "learning curves and the comparison table",
        ),
        (f"tensorboard --logdir {where}", "every training metric, live"),
    ]
    return [f"    {command}    # {what}" for command, what in commands]


def summary_markdown(
    sweep: str,
    budget: str,
    storage_path: str,
    experiment_dirs: Mapping[str, str | Path],
    status: list[str],
) -> str:
    """The whole summary: the status lines, the trial table and the next commands.

    ``experiment_dirs`` maps each algorithm run to its experiment folder; a remote storage
    (``s3://...``) is not read, so the table is left out.
    """
    lines = [f"# Sweep `{sweep}` at budget `{budget}`", "", *status, ""]
    rows = []
    for folder in experiment_dirs.values():
        if "://" in str(folder) or not Path(folder).is_dir():
            continue
        try:
            trials = load_sweep(folder)
        except ValueError:  # no trial reported a result
            continue
        trials.sort(key=lambda t: (t.seed is None, t.seed or 0, t.name))
        rows += [trial_row(t) for t in trials]
    if rows:
        lines += [
            "| " + " | ".join(COLUMNS) + " |",
            "|" + "---|" * len(COLUMNS),
            *("| " + " | ".join(row) + " |" for row in rows),
            "",
            "Success, collision: brackets are 95 % Wilson intervals over the evaluation episodes; "
            "training means are the running means over the last training episodes.",
            "",
        ]
    lines += ["Next:", "", *next_commands(storage_path), ""]
    return "\n".join(lines)


def write_summary(storage_path: str, markdown: str) -> Path | None:
    """``<storage>/summary.md`` (local storage only); returns its path or None."""
    if "://" in storage_path:
        return None
    path = Path(storage_path) / SUMMARY_FILE
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(markdown)
    return path
