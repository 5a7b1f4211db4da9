"""Does the image world model see? Its world model alone, trained on fixed episodes, and what its
posterior and its imagination draw: the levers of image learning compared in minutes, not in
the hours a reinforcement-learning run takes.

An arm is an arm of ``benchmarks/dreamer_ablation.py`` (``ablation_arms.ARMS``) on the thesis
observation (``moving_obstacles_image``: 64x64 ego image + 7 dense features): its model size and
overrides, its loss settings (KL scale, balance, free nats, loss scales, precision), its B x L,
world-model learning rate, Adam epsilon, gradient clip and weight decay, i.e. the world model
of that arm's runs, built by the same config builder. It is trained alone (no actor, critic or
imagination for them) on the same data for every arm, one world-model step per update as the
learner takes it.

Data: the line-of-sight ``follow`` driver of ``auv_ray.interpret.scripted_drivers`` (it keeps to
the path and so meets the obstacles on it) with Gaussian noise of std ``--action-noise`` on both
actions drives ``auv_ray/MovingObstacles-v0`` for ``--train-episodes`` episodes of at most
``--episode-steps`` steps, from training seeds 0, 1, ... (the noise from a generator seeded by the
episode's seed). The episodes enter DreamerV2's replay as truncated (the probe does not train the
continue head on terminations). Held-out windows: ``--eval-episodes`` episodes from seeds
``EVAL_SEED + i``, driven the same way, ``--context`` real steps then ``--horizon`` imagined ones.

Every ``--eval-every`` updates a row goes to ``<out>/<arm>_seed<k>.csv``: the world-model losses
of the update, seconds per update, and on the held-out windows (``auv_ray.interpret`` metrics,
pixel counts pooled over the windows): per class (path, static obstacle, vessel) recall,
precision and drawn share of the posterior over the context, recall of the path and of the
obstacles seen in the context at +5 imagined steps, and the image error at the context and at
+5 beside the nothing-there frame and, at +5, holding the last context frame. ``--summarize`` writes
``summary.csv`` / ``summary.md`` (each arm-seed's last row, seconds per update averaged over the
run) and ``curves.png``::

    python benchmarks/dreamer_perception.py --out results/perception \\
        --arms retnorm-entropy1e-2-bf16 retnorm-entropy1e-2-bf16-kl0.1 --updates 1500
    python benchmarks/dreamer_perception.py --out results/perception --summarize \\
        --results-dir benchmarks/results/dreamer_perception
"""

from __future__ import annotations

import argparse
import csv
import logging
import sys
import time
from pathlib import Path

import learning_common  # noqa: F401  (first: the process environment, before numpy)

# isort: split
import numpy as np
from ablation_arms import ARMS, TASKS
from learning_common import EVAL_SEED, arm_config, read_curve, write_curve

TASK = "moving_obstacles_image"
CLASSES = ("path", "static_obstacle", "vessel_obstacle")
#: The imagined step the probe reports besides the context (+k is step context + k - 1).
AHEAD = 5
COLUMNS = (
    "updates",
    "wall_s",
    "s_per_update",
    "wm_loss",
    "kl",
    "loss_image",
    "loss_dense",
    *(f"post_{name}_{rate}" for name in CLASSES for rate in ("recall", "precision", "drawn")),
    f"ahead{AHEAD}_path_recall",
    f"ahead{AHEAD}_static_obstacle_seen_recall",
    f"ahead{AHEAD}_vessel_obstacle_seen_recall",
    "post_image_mse",
    "post_image_mse_empty",
    f"ahead{AHEAD}_image_mse",
    f"ahead{AHEAD}_image_mse_hold",
    f"ahead{AHEAD}_image_mse_empty",
)


def arm_by_name(name: str):
    arms = {arm.name: arm for arm in ARMS}
    if name not in arms:
        raise SystemExit(f"unknown arm {name!r}; known: {', '.join(arms)}")
    return arms[name]


def build(arm_name: str, seed: int):
    """The arm's RLlib config (as its runs get it) and its RLModule on the image task's spaces."""
    from ray.rllib.core import DEFAULT_MODULE_ID

    from auv_ray.experiments.environments import create_env

    task = TASKS[TASK]
    config = arm_config(arm_by_name(arm_name).plan(task, eval_every=1000), seed)
    env = create_env(task.env_id, task.env_config)
    spaces = {DEFAULT_MODULE_ID: (env.observation_space, env.action_space)}
    module = config.get_rl_module_spec(spaces=spaces).build()
    return config, module, env


def driven_windows(env, seeds, n_steps: int, noise: float, extras: bool):
    """One ``EpisodeWindow`` per seed: the noisy ``follow`` driver for up to ``n_steps`` steps."""
    from auv_ray.interpret.env_probe import EnvProbe
    from auv_ray.interpret.imagined_episodes import record_window
    from auv_ray.interpret.scripted_drivers import follow

    windows = []
    env_probe = EnvProbe(env)
    for seed in seeds:
        rng = np.random.default_rng(seed)

        def next_action(obs, info, rng=rng) -> np.ndarray:
            velocity, lookahead, reading = env_probe.reward_inputs()
            action = follow(info["state"], velocity, lookahead, reading, 0)
            return np.clip(action + noise * rng.standard_normal(2), -1.0, 1.0).astype(np.float32)

        windows.append(record_window(env, next_action, seed, n_steps, extras=extras))
    return windows


def full_windows(env, count: int, n_steps: int, noise: float):
    """``count`` held-out windows of ``n_steps`` steps with extras: seeds ``EVAL_SEED + i`` in
    order, skipping episodes that end sooner (a collision in the first steps)."""
    windows: list = []
    seed = EVAL_SEED
    while len(windows) < count:
        if seed >= EVAL_SEED + 10 * count:
            raise SystemExit(
                f"fewer than {count} of {10 * count} held-out episodes last {n_steps} steps"
            )
        (window,) = driven_windows(env, [seed], n_steps, noise, extras=True)
        if len(window.actions) == n_steps:
            windows.append(window)
        seed += 1
    return windows


def fill_replay(config, env, windows):
    """DreamerV2's replay holding ``windows`` as truncated episodes."""
    from ray.rllib.env.single_agent_episode import SingleAgentEpisode

    from auv_ray.algorithms.dreamerv2.replay import DreamerReplayBuffer

    replay = DreamerReplayBuffer(
        env.observation_space, env.action_space, capacity=10**9, seed=config.seed
    )
    for window in windows:
        n = len(window.actions) - 1  # the last observation has no successor here
        observations = [{k: v[t] for k, v in window.obs.items()} for t in range(n + 1)]
        replay.add(
            [
                SingleAgentEpisode(
                    observations=observations,
                    actions=list(window.actions[:n]),
                    rewards=list(window.rewards[:n]),
                    truncated=True,
                    len_lookback_buffer=0,
                ).to_numpy()
            ]
        )
    return replay


class WorldModelStep:
    """One world-model step as the learner takes it: loss, global-norm clip, decay, fused Adam."""

    def __init__(self, config, model):
        import torch

        lr = config.world_model_lr
        if not isinstance(lr, int | float):
            raise SystemExit(f"world_model_lr must be a number here, got {lr!r}")
        self.params = list(model.world_model.parameters())
        self.optimizer = torch.optim.Adam(self.params, lr=lr, eps=config.adam_eps, fused=True)
        self.clip, self.decay = config.grad_clip_norm, config.weight_decay
        self.model, self.loss_config = model, config.loss_config()

    def __call__(self, batch: dict) -> dict[str, float]:
        import torch

        loss, metrics = self.model.world_model_loss(batch, self.loss_config)
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(self.params, self.clip)
        if self.decay:
            with torch.no_grad():
                for param in self.params:
                    param.mul_(1.0 - self.decay)
        self.optimizer.step()
        return {key: float(value) for key, value in metrics.items()}


def probe(model, env, windows, context: int) -> dict[str, float]:
    """The held-out metrics of the module docstring, pixel counts pooled over ``windows``."""
    import torch

    from auv_ray.envs.image import IMAGE_COLOURS_BY_NAME
    from auv_ray.interpret import image_metrics, imagination
    from auv_ray.interpret.imagined_episodes import imagine_window

    counts, errors = [], []
    with torch.no_grad():
        for window in windows:
            predicted = imagine_window(model, window, context)
            truth, pred = window.obs["image"], predicted["image"].astype(np.uint8)
            counts.append(
                image_metrics.class_counts(
                    truth, pred, IMAGE_COLOURS_BY_NAME, window.labels, context
                )
            )
            errors.append(
                imagination.per_step_errors(
                    truth, pred, None, None, context, empty_images_T=window.empty_images
                )
            )
    pooled = image_metrics.pooled_counts(counts)
    in_context = image_metrics.rates({k: v[:context].sum(keepdims=True) for k, v in pooled.items()})
    step = context + AHEAD - 1
    ahead = image_metrics.rates({k: v[step : step + 1] for k, v in pooled.items()})
    row = {f"post_{name}": float(value[0]) for name, value in in_context.items()}
    row.update({f"ahead{AHEAD}_{name}": float(value[0]) for name, value in ahead.items()})
    for name in ("image_mse", "image_mse_empty"):
        row[f"post_{name}"] = float(np.mean([e[name][:context].mean() for e in errors]))
    for name in ("image_mse", "image_mse_hold", "image_mse_empty"):
        row[f"ahead{AHEAD}_{name}"] = float(np.mean([e[name][step] for e in errors]))
    return row


def curve_path(out: Path, arm: str, seed: int) -> Path:
    return out / f"{arm}_seed{seed}.csv"


def train_arm(arm: str, seed: int, args) -> Path:
    import torch

    torch.set_num_threads(1)
    config, module, env = build(arm, seed)
    model = module.model
    started = time.perf_counter()
    train = fill_replay(
        config,
        env,
        driven_windows(
            env, range(args.train_episodes), args.episode_steps, args.action_noise, extras=False
        ),
    )
    held_out = full_windows(env, args.eval_episodes, args.context + args.horizon, args.action_noise)
    print(
        f"{arm} seed {seed}: {train.get_num_timesteps()} replay rows, {len(held_out)} held-out "
        f"windows in {time.perf_counter() - started:.0f} s",
        flush=True,
    )
    step = WorldModelStep(config, model)
    B, L = config.batch_size_B, config.batch_length_L
    rows, clock, timed = [], 0.0, 0
    for update in range(1, args.updates + 1):
        batch = {
            key: (
                {k: torch.as_tensor(v) for k, v in value.items()}
                if isinstance(value, dict)
                else torch.as_tensor(value)
            )
            for key, value in train.sample(B, L).items()
        }
        tick = time.perf_counter()
        metrics = step(batch)
        clock += time.perf_counter() - tick
        timed += 1
        if update % args.eval_every and update != args.updates:
            continue
        model.eval()
        row = {
            "updates": update,
            "wall_s": round(time.perf_counter() - started, 1),
            "s_per_update": clock / timed,
            "wm_loss": metrics["wm/loss"],
            "kl": metrics["wm/kl"],
            "loss_image": metrics["wm/loss_image"],
            "loss_dense": metrics["wm/loss_dense"],
            **probe(model, env, held_out, args.context),
        }
        model.train()
        rows.append({key: row[key] for key in COLUMNS})
        clock, timed = 0.0, 0
        write_curve(curve_path(args.out, arm, seed), rows, COLUMNS)
        print(
            f"{arm} seed {seed} update {update}: wm {row['wm_loss']:.1f}, posterior recall "
            + ", ".join(f"{n} {row[f'post_{n}_recall']:.2f}" for n in CLASSES)
            + f"; +{AHEAD} path {row[f'ahead{AHEAD}_path_recall']:.2f}",
            flush=True,
        )
    env.close()
    return curve_path(args.out, arm, seed)


SUMMARY_COLUMNS = ("arm", "seed", *COLUMNS)


def summarize(args) -> None:
    found = sorted(args.out.glob("*_seed*.csv"))
    if not found:
        raise SystemExit(f"no <arm>_seed<k>.csv curves in {args.out}")
    rows = []
    for path in found:
        arm, seed = path.stem.rsplit("_seed", 1)
        curve = read_curve(path)
        row = {"arm": arm, "seed": seed, **{k: curve[-1][k] for k in COLUMNS}}
        row["s_per_update"] = np.mean([float(r["s_per_update"]) for r in curve])
        rows.append(row)
    results = args.results_dir or args.out
    results.mkdir(parents=True, exist_ok=True)
    with (results / "summary.csv").open("w", newline="") as handle:
        writer = csv.DictWriter(handle, SUMMARY_COLUMNS)
        writer.writeheader()
        writer.writerows(rows)
    for path in found:
        (results / path.name).write_text(path.read_text())
    lines = [
        "| arm | seed | updates | s / update (mean) | posterior recall: path / static / vessel | "
        f"drawn: path / static / vessel | +{AHEAD} recall: path / seen static / seen vessel | "
        f"image MSE +{AHEAD}: model / hold / nothing there |",
        "|---|---|---|---|---|---|---|---|",
    ]

    def three(r: dict, prefix: str, names, rate: str) -> str:
        return " / ".join(f"{float(r[f'{prefix}_{n}_{rate}']):.2f}" for n in names)

    for r in rows:
        mse = " / ".join(
            f"{float(r[f'ahead{AHEAD}_{n}']):.4f}"
            for n in ("image_mse", "image_mse_hold", "image_mse_empty")
        )
        seen = ("path_recall", "static_obstacle_seen_recall", "vessel_obstacle_seen_recall")
        lines.append(
            f"| {r['arm']} | {r['seed']} | {int(float(r['updates'])):,} | "
            f"{float(r['s_per_update']):.2f} | {three(r, 'post', CLASSES, 'recall')} | "
            f"{three(r, 'post', CLASSES, 'drawn')} | "
            + " / ".join(f"{float(r[f'ahead{AHEAD}_{n}']):.2f}" for n in seen)
            + f" | {mse} |"
        )
    (results / "summary.md").write_text("\n".join(lines) + "\n")
    _plot({path.stem: read_curve(path) for path in found}, results / "curves.png")
    print(f"wrote {results / 'summary.md'} and curves.png")


def _plot(curves: dict[str, list[dict]], png: Path) -> None:
    """Per class, the posterior's recall and drawn share against updates, a line per curve."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, len(CLASSES), figsize=(11, 5.5), sharex=True, sharey="row")
    for index, (name, rows) in enumerate(sorted(curves.items())):
        updates = [float(r["updates"]) for r in rows]
        for column, cls in enumerate(CLASSES):
            for row, rate in enumerate(("recall", "drawn")):
                axes[row, column].plot(
                    updates,
                    [float(r[f"post_{cls}_{rate}"]) for r in rows],
                    "o-",
                    color=f"C{index}",
                    ms=3,
                    label=name,
                )
    for column, cls in enumerate(CLASSES):
        axes[0, column].set_title(cls.replace("_", " "))
        axes[1, column].set_xlabel("world-model updates")
    axes[0, 0].set_ylabel("posterior recall")
    axes[1, 0].set_ylabel("posterior drawn share")
    axes[0, -1].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.suptitle("What the image world model draws of the held-out context frames")
    fig.tight_layout()
    fig.savefig(png, dpi=90, bbox_inches="tight")
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, required=True, help="folder of the curves")
    parser.add_argument("--arms", nargs="+", default=["retnorm-entropy1e-2-bf16-kl0.1"])
    parser.add_argument("--seeds", type=int, nargs="+", default=[0])
    parser.add_argument("--updates", type=int, default=1500)
    parser.add_argument("--eval-every", type=int, default=250)
    parser.add_argument("--train-episodes", type=int, default=40)
    parser.add_argument("--episode-steps", type=int, default=500)
    parser.add_argument("--action-noise", type=float, default=0.3)
    parser.add_argument("--eval-episodes", type=int, default=20)
    parser.add_argument("--context", type=int, default=5)
    parser.add_argument("--horizon", type=int, default=10)
    parser.add_argument("--summarize", action="store_true")
    parser.add_argument("--results-dir", type=Path, help="where --summarize writes (default --out)")
    args = parser.parse_args()
    logging.basicConfig(level=logging.WARNING)
    if args.summarize:
        summarize(args)
        return
    for name in args.arms:
        arm_by_name(name)
    if args.horizon < AHEAD:
        raise SystemExit(f"--horizon must be at least {AHEAD}, got {args.horizon}")
    args.out.mkdir(parents=True, exist_ok=True)
    for arm in args.arms:
        for seed in args.seeds:
            path = curve_path(args.out, arm, seed)
            if path.exists() and int(float(read_curve(path)[-1]["updates"])) >= args.updates:
                print(f"{arm} seed {seed}: done already, skipped")
                continue  # an unfinished curve is trained again from the start
            train_arm(arm, seed, args)


if __name__ == "__main__":
    sys.exit(main())
