"""The report of ``benchmarks/dreamer_ablation.py``: one row per finished arm-seed
(``ablation.csv`` / ``ablation.md``) and the curves of every arm (``curves.png``)."""

from __future__ import annotations

import csv
import json
from pathlib import Path

from ablation_arms import ARMS, CURVE_KEYS, CURVE_TITLES


def summarize(args) -> None:
    """``ablation.csv`` / ``ablation.md`` (one row per arm-seed) and ``curves.png``."""
    from auv_ray.evaluation.stats import wilson_interval

    results = args.results_dir or args.out
    results.mkdir(parents=True, exist_ok=True)
    rows = []
    for arm in ARMS:
        for final in sorted((args.out / arm.name).glob("seed*/final.json")):
            data = json.loads(final.read_text())
            successes = int(sum(data["episodes"]["successes"]))
            n = len(data["episodes"]["successes"])
            interval = wilson_interval(successes, n)
            low, high = interval.ci_low, interval.ci_high
            rows.append(
                {
                    "arm": arm.name,
                    "seed": data["seed"],
                    "env_steps": data["env_steps"],
                    "updates": data["updates"],
                    "success": successes / n,
                    "success_ci_low": low,
                    "success_ci_high": high,
                    "episodes": n,
                    "return_mean": data["eval_return_mean"],
                    "entropy_dim0": data["entropy_dim0"],
                    "entropy_dim1": data["entropy_dim1"],
                    "thrust_small_heading": data["thrust_small_heading"],
                    "thrust_large_heading": data["thrust_large_heading"],
                    "wall_min": data["wall_s"] / 60.0,
                    "what": arm.what,
                }
            )
    if not rows:
        raise SystemExit(f"no finished arms under {args.out}")
    with (results / "ablation.csv").open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    header = (
        "| arm | seed | success [95 % CI] | return | entropy a0 / a1 | thrust χ < 45° / > 90° "
        "| env steps | updates | wall [min] |\n|---|---|---|---|---|---|---|---|---|\n"
    )
    lines = [
        f"| {r['arm']} | {r['seed']} | {r['success']:.0%} [{r['success_ci_low']:.0%}, "
        f"{r['success_ci_high']:.0%}] ({r['episodes']} ep.) | {r['return_mean']:.0f} | "
        f"{r['entropy_dim0']:.2f} / {r['entropy_dim1']:.2f} | "
        f"{r['thrust_small_heading']:.2f} / {r['thrust_large_heading']:.2f} | "
        f"{r['env_steps']} | {r['updates']} | {r['wall_min']:.1f} |"
        for r in rows
    ]
    (results / "ablation.md").write_text(header + "\n".join(lines) + "\n")
    print(header + "\n".join(lines))
    _plot_curves(args.out, results / "curves.png")


def _plot_curves(out: Path, png: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(14, 8), sharex=True)
    cycle = plt.get_cmap("tab20").colors  # one colour per arm, line style per seed
    for index, arm in enumerate(ARMS):
        color = cycle[index % len(cycle)]
        for curve in sorted((out / arm.name).glob("seed*/curve.csv")):
            with curve.open() as f:
                data = list(csv.DictReader(f))
            if not data:
                continue
            seed = int(curve.parent.name.removeprefix("seed"))
            steps = [int(r["env_steps"]) for r in data]
            style = ("o-", "s--", "^:")[seed % 3]
            label = f"{arm.name} seed {seed}"
            for ax, key in zip(axes.flat, CURVE_KEYS, strict=True):
                values = [float(r[key]) for r in data]
                ax.plot(steps, values, style, color=color, ms=3, lw=1, label=label)
    for ax, title in zip(axes.flat, CURVE_TITLES, strict=True):
        ax.set_title(title)
    for ax in axes[1]:
        ax.set_xlabel("env steps (prefill included)")
    axes[1, 1].axhline(-1.577, color="k", ls="--", lw=1)
    axes[0, 1].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0))
    fig.tight_layout()
    fig.savefig(png, dpi=90)
    plt.close(fig)
