"""Seconds per DreamerV2 gradient update at each size preset, against RLlib's own DreamerV3.

One update = world-model + actor + critic losses, a backward pass per optimizer (like the
learner), global-norm clipping at 100 and three Adam steps. Batch B × L of 64×64×3 image + 7-dim
dense observations with a 2-d Box action, imagination horizon H. RLlib's DreamerV3 is timed in the
same process on the same batch shape through its own TorchLearner (``Learner.update``), with the
model size nearest in parameter count to each of our presets (its encoder takes one image key, so
it gets the image only). The two are timed alternately, update by update, and the speed-up is the
median of the per-pair ratios: on a shared machine the absolute seconds drift with the load, the
ratio much less.

Usage::

    python benchmarks/dreamer_update.py                     # nano, small, thesis vs RLlib DV3
    python benchmarks/dreamer_update.py --sizes small --repeats 5 --no-rllib
"""

from __future__ import annotations

import argparse
import logging
import os
import statistics
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
import torch  # noqa: E402

from auv_ray.algorithms.dreamerv2.dreamer_model import DreamerV2Model  # noqa: E402

RLLIB_SIZES = ("nano", "micro", "mini", "XXS", "XS", "S")

OBS_SPACE = gym.spaces.Dict(
    {
        "dense": gym.spaces.Box(-1.0, 1.0, (7,), np.float32),
        "image": gym.spaces.Box(0, 255, (64, 64, 3), np.uint8),
    }
)
ACTION_SPACE = gym.spaces.Box(-1.0, 1.0, (2,), np.float32)


def make_batch(batch: int, length: int, seed: int = 0) -> dict:
    """Random replay batch in the DreamerV2 alignment (is_first at the window start)."""
    gen = torch.Generator().manual_seed(seed)
    is_first = torch.zeros(batch, length)
    is_first[:, 0] = 1.0
    prev_actions = torch.rand(batch, length, 2, generator=gen) * 2 - 1
    prev_actions[:, 0] = 0.0
    return {
        "obs": {
            "dense": torch.randn(batch, length, 7, generator=gen),
            "image": torch.randint(
                0, 256, (batch, length, 64, 64, 3), generator=gen, dtype=torch.uint8
            ),
        },
        "prev_actions": prev_actions,
        "rewards": torch.randn(batch, length, generator=gen),
        "is_first": is_first,
        "is_terminated": torch.zeros(batch, length),
    }


def ours_update_fn(size: str, batch: dict, horizon: int):
    """(update function, parameter counts) for our model with three Adam optimizers."""
    model = DreamerV2Model(OBS_SPACE, ACTION_SPACE, {"model_size": size, "seed": 0})
    parts = {"world_model": model.world_model, "actor": model.actor, "critic": model.critic}
    lrs = {"world_model": 1e-4, "actor": 8e-5, "critic": 8e-5}
    optimizers = {
        name: torch.optim.Adam(module.parameters(), lr=lrs[name], eps=1e-5)
        for name, module in parts.items()
    }
    hyper = {"horizon": horizon}

    def update() -> None:
        losses, _ = model.compute_losses(batch, hyper)
        for index, name in enumerate(("actor", "critic", "world_model")):
            optimizers[name].zero_grad(set_to_none=True)
            losses[name].backward(retain_graph=index < 2)
        for name, module in parts.items():
            torch.nn.utils.clip_grad_norm_(module.parameters(), 100.0)
            optimizers[name].step()

    return update, model.parameter_counts()


def time_interleaved(fns: dict, repeats: int, warmup: int) -> dict[str, list[float]]:
    """Seconds per call of each function, alternating between them so that load drifts on a
    shared machine hit all of them alike."""
    for _ in range(warmup):
        for fn in fns.values():
            fn()
    times: dict[str, list[float]] = {name: [] for name in fns}
    for _ in range(repeats):
        for name, fn in fns.items():
            start = time.perf_counter()
            fn()
            times[name].append(time.perf_counter() - start)
    return times


def rllib_learner(size: str, batch_size: int, length: int, horizon: int):
    """RLlib DreamerV3 TorchLearner built locally (no Ray workers) for image observations."""
    from ray.rllib.algorithms.dreamerv3 import DreamerV3Config

    config = (
        DreamerV3Config()
        .framework("torch")
        .environment(
            observation_space=gym.spaces.Box(-1.0, 1.0, (64, 64, 3), np.float32),
            action_space=ACTION_SPACE,
        )
        .training(
            model_size=size, batch_size_B=batch_size, batch_length_T=length, horizon_H=horizon
        )
        .reporting(
            report_images_and_videos=False,
            report_dream_data=False,
            report_individual_batch_item_stats=False,
        )
        .learners(num_learners=0)
        .env_runners(num_env_runners=0)
    )
    learner = config.build_learner()
    return learner, config


def rllib_param_count(learner) -> int:
    from ray.rllib.core import DEFAULT_MODULE_ID

    module = learner.module[DEFAULT_MODULE_ID]
    return sum(p.numel() for name, p in module.named_parameters() if "ema" not in name)


def rllib_update_fn(learner, batch_size: int, length: int):
    """Update function feeding RLlib's DreamerV3 learner a fixed random [B, T] batch."""
    from ray.rllib.core import DEFAULT_MODULE_ID
    from ray.rllib.policy.sample_batch import MultiAgentBatch, SampleBatch
    from ray.rllib.utils.metrics import NUM_ENV_STEPS_SAMPLED_LIFETIME

    rng = np.random.default_rng(0)
    is_first = np.zeros((batch_size, length), np.float32)
    is_first[:, 0] = 1.0
    sample = {
        "obs": rng.uniform(-1, 1, (batch_size, length, 64, 64, 3)).astype(np.float32),
        "actions": rng.uniform(-1, 1, (batch_size, length, 2)).astype(np.float32),
        "rewards": rng.normal(size=(batch_size, length)).astype(np.float32),
        "is_first": is_first,
        "is_terminated": np.zeros((batch_size, length), np.float32),
    }
    ma_batch = MultiAgentBatch({DEFAULT_MODULE_ID: SampleBatch(sample)}, batch_size * length)

    def update() -> None:
        learner.update(batch=ma_batch, timesteps={NUM_ENV_STEPS_SAMPLED_LIFETIME: 1})

    return update


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sizes", nargs="+", default=["nano", "small", "thesis"])
    parser.add_argument("--batch", type=int, default=16)
    parser.add_argument("--length", type=int, default=50)
    parser.add_argument("--horizon", type=int, default=15)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--warmup", type=int, default=1)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--no-rllib", action="store_true", help="time our model only")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    logging.basicConfig(level=logging.WARNING)

    batch = make_batch(args.batch, args.length)
    steps = args.batch * args.length
    rllib_learners: dict[str, tuple[int, object]] = {}
    if not args.no_rllib:
        for size in RLLIB_SIZES:
            learner, _ = rllib_learner(size, args.batch, args.length, args.horizon)
            rllib_learners[size] = (rllib_param_count(learner), learner)
    rows = []
    for size in args.sizes:
        ours, counts = ours_update_fn(size, batch, args.horizon)
        print(f"ours {size}: {counts}", flush=True)
        fns = {"ours": ours}
        row = {"size": size, "params": counts["total"]}
        if rllib_learners:
            nearest = min(rllib_learners, key=lambda k: abs(rllib_learners[k][0] - counts["total"]))
            count, learner = rllib_learners[nearest]
            fns["rllib"] = rllib_update_fn(learner, args.batch, args.length)
            row.update(rllib_size=nearest, rllib_params=count)
        times = time_interleaved(fns, args.repeats, args.warmup)
        row["s"] = statistics.median(times["ours"])
        if "rllib" in times:
            row["rllib_s"] = statistics.median(times["rllib"])
            row["ratio"] = statistics.median(
                r / o for r, o in zip(times["rllib"], times["ours"], strict=True)
            )
        row["load"] = os.getloadavg()[0]
        rows.append(row)
        print(
            _format_row(row, steps),
            {k: [round(t, 3) for t in v] for k, v in times.items()},
            flush=True,
        )

    print()
    print(
        f"B={args.batch} L={args.length} H={args.horizon}, image 64x64x3 + dense 7, Box(2), "
        f"torch threads {args.threads}, {args.repeats} interleaved repeats after {args.warmup} "
        "warm-up; speed-up = median of per-repeat RLlib/ours ratios"
    )
    print(
        "| preset | params | s/update | replayed steps/s | RLlib DV3 size | RLlib params "
        "| RLlib s/update | speed-up | load avg |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for row in rows:
        print(_format_row(row, steps))


def _format_row(row: dict, steps: int) -> str:
    ours = (
        f"| {row['size']} | {row['params'] / 1e6:.2f} M | {row['s']:.3f} | {steps / row['s']:.0f} |"
    )
    load = f" {row['load']:.1f} |"
    if "rllib_s" not in row:
        return ours + " – | – | – | – |" + load
    return (
        ours
        + (
            f" {row['rllib_size']} | {row['rllib_params'] / 1e6:.2f} M | {row['rllib_s']:.3f} "
            f"| {row['ratio']:.2f}× |"
        )
        + load
    )


if __name__ == "__main__":
    main()
