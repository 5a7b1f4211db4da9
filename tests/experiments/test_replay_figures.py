"""The replay figures quoted in the sweep files are what the replay budget computes."""

from __future__ import annotations

import re

import pytest

from auv_ray.algorithms.dreamerv2.replay_budget import format_figure
from auv_ray.experiments.environments import make_experiment_env
from auv_ray.experiments.sweeps import SWEEP_DIR, available_sweeps, budgets_of, resolve_sweep

FIGURE = re.compile(r"replay_capacity:\s*(\d+)\s*#\s*(\d+ B/row, [\d.]+ [GM]B)")
EXTENDS = re.compile(r"^\s*extends:\s*([\w/.]+)", re.MULTILINE)
QUOTED_FROM_ROWS = 100_000  # smaller replays (CI sweeps) need no figure


def _dreamer_sweeps() -> list[str]:
    return [
        s
        for s in available_sweeps()
        if any(e.algorithm == "dreamerv2" for e in resolve_sweep(s, "quick").experiments)
    ]


def _source_texts(name: str) -> list[str]:
    """The text of sweep or block ``name`` and of every file it extends, depth first."""
    text = (SWEEP_DIR / f"{name}.yaml").read_text()
    return [text, *(t for parent in EXTENDS.findall(text) for t in _source_texts(parent))]


@pytest.mark.parametrize("sweep", _dreamer_sweeps())
def test_quoted_replay_figures_match_the_env_spaces(sweep):
    figures = [FIGURE.findall(text) for text in _source_texts(sweep)]
    quoted: dict[str, set[str]] = {}
    for capacity, figure in (pair for found in figures for pair in found):
        quoted.setdefault(capacity, set()).add(figure)
    for budget in budgets_of(sweep):
        (exp,) = resolve_sweep(sweep, budget, algorithms=["dreamerv2"]).experiments
        capacity = exp.training.get("replay_capacity")
        if capacity is None or capacity < QUOTED_FROM_ROWS:
            continue
        assert str(capacity) in quoted, f"{sweep} {budget}: no figure beside replay_capacity"
        env = make_experiment_env(exp.env, exp.env_config)
        expected = format_figure(capacity, env.observation_space, env.action_space)
        env.close()
        assert expected in quoted[str(capacity)], f"{sweep} {budget}: replay_capacity {capacity}"
