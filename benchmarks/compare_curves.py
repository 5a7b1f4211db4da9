"""Two or more groups of learning curves side by side: a table at chosen env steps and a figure.

Each group is ``LABEL=GLOB``: the ``curve.csv`` files that ``benchmarks/dreamer_ablation.py``
writes per arm-seed (columns ``env_steps``, ``wall_s``, ``eval_episodes``, ``eval_success_rate``,
``eval_return_mean``), one file per seed. The table gives, per group, seed and requested env
step, the success with its 95 % Wilson interval over that evaluation's episodes, the mean return
and the wall-clock minutes to get there; the figure plots success and return against env steps
and against wall-clock minutes. A second table pools each group's seeds at every requested env
step that all of them reached: the successes over all their episodes, with the Wilson interval of
the pooled count.

Usage::

    python benchmarks/compare_curves.py \\
        --group "float32=results/mo/retnorm-entropy1e-2/seed*/curve.csv" \\
        --group "bfloat16=results/mo_bf16/retnorm-entropy1e-2-bf16/seed*/curve.csv" \\
        --at 11010 25010 --out results/precision
"""

from __future__ import annotations

import argparse
import csv
import glob
from pathlib import Path

from ablation_arms import INT_COLUMNS
from learning_common import read_curve

from auv_ray.evaluation.stats import wilson_interval

#: label -> [(curve file, its rows)], one file per seed.
Groups = dict[str, list[tuple[Path, list[dict]]]]


def curve_name(path: Path) -> str:
    """``seed0`` for ``.../seed0/curve.csv``, else the file's stem (``dreamerv2_seed0``)."""
    return path.parent.name if path.name == "curve.csv" else path.stem


def parse_group(text: str) -> tuple[str, list[Path]]:
    label, sep, pattern = text.partition("=")
    if not sep or not label or not pattern:
        raise argparse.ArgumentTypeError(f"--group must be LABEL=GLOB, got {text!r}")
    paths = sorted(Path(p) for p in glob.glob(pattern))
    if not paths:
        raise argparse.ArgumentTypeError(f"--group {label}: no files match {pattern!r}")
    return label, paths


def table_rows(groups: Groups, at: list[int]) -> list[dict]:
    rows = []
    for label, curves in groups.items():
        for path, data in curves:
            by_step = {r["env_steps"]: r for r in data}
            for step in at:
                if step not in by_step:
                    continue
                r = by_step[step]
                episodes = r["eval_episodes"]
                successes = round(r["eval_success_rate"] * episodes)
                interval = wilson_interval(successes, episodes)
                rows.append(
                    {
                        "group": label,
                        "curve": curve_name(path),
                        "env_steps": step,
                        "episodes": episodes,
                        "success": successes / episodes,
                        "success_ci_low": interval.ci_low,
                        "success_ci_high": interval.ci_high,
                        "return_mean": r["eval_return_mean"],
                        "wall_min": r["wall_s"] / 60.0,
                    }
                )
    return rows


def pooled_rows(rows: list[dict], groups: Groups) -> list[dict]:
    """Per group and env step that every one of the group's curves reached: the pooled successes
    over all their evaluation episodes, its Wilson interval and the episode-weighted mean return."""
    pooled = []
    for label, curves in groups.items():
        steps = sorted({r["env_steps"] for r in rows if r["group"] == label})
        for step in steps:
            at_step = [r for r in rows if r["group"] == label and r["env_steps"] == step]
            if len(at_step) < len(curves):
                continue
            episodes = sum(r["episodes"] for r in at_step)
            successes = sum(round(r["success"] * r["episodes"]) for r in at_step)
            interval = wilson_interval(successes, episodes)
            pooled.append(
                {
                    "group": label,
                    "env_steps": step,
                    "seeds": len(at_step),
                    "episodes": episodes,
                    "success": successes / episodes,
                    "success_ci_low": interval.ci_low,
                    "success_ci_high": interval.ci_high,
                    "return_mean": sum(r["return_mean"] * r["episodes"] for r in at_step)
                    / episodes,
                }
            )
    return pooled


def pooled_markdown(pooled: list[dict]) -> str:
    header = ["group", "env steps", "seeds", "pooled success [95 % CI]", "return"]
    body = [
        [r["group"], f"{r['env_steps']:,}", str(r["seeds"]), _success_cell(r, 1)]
        + [f"{r['return_mean']:+.0f}"]
        for r in pooled
    ]
    return _markdown_table(header, body)


def _success_cell(row: dict, decimals: int) -> str:
    """``77.0% [71%, 82%] (200 ep.)``: the success rate, its 95 % interval, the episodes."""
    return (
        f"{row['success']:.{decimals}%} [{row['success_ci_low']:.0%}, "
        f"{row['success_ci_high']:.0%}] ({row['episodes']} ep.)"
    )


def _markdown_table(header: list[str], body: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(cells) + " |" for cells in body]
    return "\n".join(lines) + "\n"


def _write_csv(path: Path, rows: list[dict]) -> None:
    with path.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]) if rows else ["group"])
        writer.writeheader()
        writer.writerows(rows)


def markdown(rows: list[dict]) -> str:
    header = ["group", "curve", "env steps", "success [95 % CI]", "return", "wall [min]"]
    body = [
        [r["group"], r["curve"], f"{r['env_steps']:,}", _success_cell(r, 0)]
        + [f"{r['return_mean']:+.0f}", f"{r['wall_min']:.1f}"]
        for r in rows
    ]
    return _markdown_table(header, body)


def plot(groups: Groups, png: Path, until: int | None, title: str | None) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(12, 7))
    colors = plt.get_cmap("tab10").colors
    for index, (label, curves) in enumerate(groups.items()):
        for (path, all_rows), style in zip(curves, ("o-", "s--", "^:", "d-."), strict=False):
            data = [r for r in all_rows if until is None or r["env_steps"] <= until]
            steps = [r["env_steps"] for r in data]
            minutes = [r["wall_s"] / 60.0 for r in data]
            name = f"{label} {curve_name(path)}"
            for row, key in enumerate(("eval_success_rate", "eval_return_mean")):
                values = [r[key] for r in data]
                kwargs = {"color": colors[index % len(colors)], "ms": 3, "lw": 1}
                axes[row, 0].plot(steps, values, style, label=name, **kwargs)
                axes[row, 1].plot(minutes, values, style, label=name, **kwargs)
    for col, xlabel in enumerate(("env steps (prefill included)", "wall-clock minutes")):
        axes[0, col].set_ylabel("greedy success rate")
        axes[1, col].set_ylabel("greedy return")
        axes[1, col].set_xlabel(xlabel)
    axes[0, 1].legend(fontsize=8)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(png, dpi=90)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--group", type=parse_group, action="append", required=True)
    parser.add_argument("--at", type=int, nargs="+", required=True, help="env steps to tabulate")
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--until", type=int, help="plot env steps up to this many only")
    parser.add_argument("--title", help="figure title")
    args = parser.parse_args()
    groups = {
        label: [(path, read_curve(path, INT_COLUMNS)) for path in paths]
        for label, paths in args.group
    }
    if len(groups) != len(args.group):
        parser.error("--group labels must be distinct")
    args.out.mkdir(parents=True, exist_ok=True)
    rows = table_rows(groups, args.at)
    pooled = pooled_rows(rows, groups)
    _write_csv(args.out / "comparison.csv", rows)
    _write_csv(args.out / "pooled.csv", pooled)
    text = markdown(rows) + "\nPooled over each group's seeds:\n\n" + pooled_markdown(pooled)
    (args.out / "comparison.md").write_text(text)
    plot(groups, args.out / "curves.png", args.until, args.title)
    print(text)


if __name__ == "__main__":
    main()
