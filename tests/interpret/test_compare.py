"""The sweep comparison on a Tune-layout folder written here (fast); real sweeps: slow tests."""

import csv
import json
import math

import numpy as np
import pytest
from _evaluations import write_evaluation
from PIL import Image
from scipy import stats

from auv_ray import compare
from auv_ray.interpret import comparison_plots
from auv_ray.interpret.tune_results import load_sweep

COLUMNS = (
    "training_iteration",
    "num_env_steps_sampled_lifetime",
    "time_total_s",
    "env_runners/episode_return_mean",
    "env_runners/success_rate",
    "env_runners/collision_rate",
)


def _write_trial(root, experiment, name, seed, rows):
    trial = root / experiment / name
    trial.mkdir(parents=True)
    (trial / "params.json").write_text(
        json.dumps({"seed": seed, "env": "auv_ray/MovingObstacles-v0"})
    )
    with (trial / "progress.csv").open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(COLUMNS + ("done",))
        for row in rows:
            writer.writerow(
                [("" if isinstance(v, float) and math.isnan(v) else v) for v in row] + [False]
            )
    (trial / "checkpoint_000001").mkdir()
    (trial / "checkpoint_000001" / "progress.csv").write_text("decoy\n")  # never read as a trial
    return trial


@pytest.fixture
def sweep(tmp_path):
    rng = np.random.default_rng(0)
    finals = {"PPO": [], "DreamerV2": []}
    for algorithm, steps_per_iter in (("PPO", 400), ("DreamerV2", 250)):
        for seed in range(3):
            rows = []
            for it in range(1, 7):
                success = float(np.clip(0.1 * it + 0.05 * rng.standard_normal(), 0, 1))
                collision = float(1 - success)
                ret = 10.0 * it + rng.standard_normal()
                if it == 1:
                    success = collision = ret = math.nan  # no finished episode yet
                rows.append((it, it * steps_per_iter, 3.0 * it, ret, success, collision))
            finals[algorithm].append(rows[-1])
            _write_trial(
                tmp_path,
                f"{algorithm}_exp",
                f"{algorithm}_auv_{seed:05d}_{seed}_seed={seed}",
                seed,
                rows,
            )
    (tmp_path / "PPO_exp" / "empty_trial").mkdir()
    (tmp_path / "PPO_exp" / "empty_trial" / "progress.csv").write_text("")
    return tmp_path, finals


def test_reader_finds_trials_algorithms_and_seeds(sweep):
    root, _ = sweep
    trials = load_sweep(root)
    assert sorted((t.algorithm, t.seed) for t in trials) == sorted(
        (a, s) for a in ("PPO", "DreamerV2") for s in range(3)
    )
    assert all(t.n_iterations == 6 and math.isnan(t.curves["success_rate"][0]) for t in trials)


def test_table_and_plot_match_the_inputs(sweep, tmp_path_factory):
    root, finals = sweep
    out = tmp_path_factory.mktemp("out")
    assert compare.main([str(root), "--out", str(out)]) == 0
    summary = json.loads((out / "comparison.json").read_text())
    for algorithm, rows in finals.items():
        success = np.array([r[4] for r in rows])
        entry = summary["algorithms"][algorithm]
        half = stats.t.ppf(0.975, 2) * success.std(ddof=1) / np.sqrt(3)
        assert entry["n_trials"] == 3
        assert entry["success_rate"]["mean"] == pytest.approx(success.mean())
        assert entry["success_rate"]["ci95_high"] - entry["success_rate"]["mean"] == pytest.approx(
            half
        )
        assert entry["env_steps"]["mean"] == pytest.approx(rows[-1][1])
        assert entry["episode_return"]["mean"] == pytest.approx(np.mean([r[3] for r in rows]))
        for rate in ("success_rate", "collision_rate"):
            assert (
                0.0
                <= entry[rate]["ci95_low"]
                <= entry[rate]["mean"]
                <= entry[rate]["ci95_high"]
                <= 1.0
            )
    markdown = (out / "comparison.md").read_text()
    assert "published: Brudeli 2023 DreamerV2" in markdown and "84–100 %" in markdown
    assert markdown.count("| PPO |") == 1 + 3  # the summary row and one row per trial
    assert "| DreamerV2 | 3 |" in markdown
    with Image.open(out / "learning_curves.png") as image:
        assert image.size == (1350, 378)


def test_curves_are_aligned_on_env_steps_up_to_the_shortest_trial(sweep):
    root, _ = sweep
    ppo = [t for t in load_sweep(root) if t.algorithm == "PPO"]
    grid, values = comparison_plots.curve_on_grid(ppo, "success_rate")
    assert grid[-1] == pytest.approx(6 * 400) and values.shape == (3, comparison_plots.GRID_POINTS)
    assert np.isnan(values[:, grid < 800]).all()  # before the first finished episode
    np.testing.assert_allclose(values[:, -1], [t.curves["success_rate"][-1] for t in ppo])


def test_bad_results_dir_gets_one_line_errors(tmp_path, capsys):
    assert compare.main([str(tmp_path / "missing")]) == 2
    assert "results folder does not exist" in capsys.readouterr().err
    assert compare.main([str(tmp_path)]) == 2
    assert "no Tune trials" in capsys.readouterr().err


def test_evaluations_replace_training_means_where_the_sweep_made_them(sweep, tmp_path_factory):
    root, _ = sweep
    rng = np.random.default_rng(3)
    flags = []
    for trial in sorted((root / "PPO_exp").glob("PPO_*")):
        successes = rng.random(20) < 0.7
        collisions = ~successes & (rng.random(20) < 0.5)
        returns = rng.normal(100.0, 30.0, size=20)
        write_evaluation(trial, successes, collisions, returns)
        flags.append((successes, collisions, returns))
    out = tmp_path_factory.mktemp("evaluated")
    summary = compare.run(root, out)

    ppo, dreamer = summary["algorithms"]["PPO"], summary["algorithms"]["DreamerV2"]
    assert ppo["shown"] == "evaluation" and dreamer["shown"] == "training"
    assert dreamer["evaluation"] is None
    successes = np.concatenate([f[0] for f in flags])
    k, n = int(successes.sum()), successes.size
    wilson = stats.binomtest(k, n).proportion_ci(0.95, method="wilson")
    assert ppo["evaluation"]["episodes"] == n == 60
    assert ppo["evaluation"]["success_rate"]["mean"] == pytest.approx(k / n)
    assert ppo["evaluation"]["success_rate"]["ci95_low"] == pytest.approx(wilson.low)
    assert ppo["evaluation"]["success_rate"]["ci95_high"] == pytest.approx(wilson.high)
    collisions = np.concatenate([f[1] for f in flags])
    assert ppo["evaluation"]["collision_rate"]["mean"] == pytest.approx(collisions.mean())
    returns = np.concatenate([f[2] for f in flags])
    assert ppo["evaluation"]["episode_return"]["mean"] == pytest.approx(returns.mean())
    assert ppo["evaluation"]["episode_return"]["n"] == 60

    markdown = (out / "comparison.md").read_text()
    assert "| PPO | 3 | evaluation, 60 held-out episodes |" in markdown
    assert f"{100 * k / n:.1f} % [{100 * wilson.low:.1f}, {100 * wilson.high:.1f}]" in markdown
    assert "| DreamerV2 | 3 | training means |" in markdown
    per_trial = [r for r in summary["trials"] if r["algorithm"] == "PPO"]
    assert all(r["shown"] == "evaluation" and r["evaluation"]["episodes"] == 20 for r in per_trial)
