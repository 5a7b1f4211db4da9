"""Draws the two look-ahead points of ``auv_ray.envs.navigation`` before a 90° corner.

python scripts/lookahead_picture.py --out docs/img/lookahead_modes.png
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from auv_ray.envs import navigation  # noqa: E402
from auv_ray.envs.path import Path as VesselPath  # noqa: E402

LOOKAHEAD_M = 150.0
CORNER = np.array([[0.0, 0.0], [400.0, 0.0], [400.0, 400.0]])  # north, then east (NED)
VESSEL_M = np.array([330.0, 25.0])  # 70 m before the corner, 25 m to starboard


def draw(out: Path) -> Path:
    path = VesselPath(CORNER)
    s_bar = path.project(VESSEL_M)
    nearest = path.position(s_bar)
    fig, ax = plt.subplots(figsize=(5.2, 5.2), dpi=110)
    # plot east on the horizontal axis and north upward
    ax.plot(path.points_m[:, 1], path.points_m[:, 0], color="tab:green", label="path")
    ax.plot(*VESSEL_M[::-1], "o", color="tab:orange", markersize=8, label="vessel")
    ax.plot(*nearest[::-1], "s", color="black", markersize=5, label="nearest point p(s̄)")
    styles = {
        "path": ("tab:red", "along the path: p(s̄ + Δ)"),
        "tangent": ("tab:blue", "on the tangent: p(s̄) + Δ·t(s̄)"),
    }
    for mode, (colour, label) in styles.items():
        point, _ = navigation.lookahead_point(path, s_bar, LOOKAHEAD_M, mode)
        ax.plot(*point[::-1], "*", color=colour, markersize=14, label=label)
        ax.annotate(
            "",
            xy=point[::-1],
            xytext=VESSEL_M[::-1],
            arrowprops={"arrowstyle": "->", "color": colour, "linewidth": 1.5},
        )
    ax.set_xlabel("east [m]")
    ax.set_ylabel("north [m]")
    ax.set_title(f"look-ahead points, Δ = {LOOKAHEAD_M:g} m, before a 90° corner", fontsize=9)
    ax.set_aspect("equal")
    ax.set_xlim(-60, 260)
    ax.set_ylim(220, 540)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)
    plt.close(fig)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", type=Path, default=Path("docs/img/lookahead_modes.png"))
    print(draw(parser.parse_args().out))


if __name__ == "__main__":
    main()
