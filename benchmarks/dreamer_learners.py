"""Seconds per DreamerV2 ``LearnerGroup.update`` with one learner (in-process) and with two remote
learners (torch DDP over gloo, each on half of the batch).

A fixed random Pendulum-shaped batch (3-dim vector observation, 1-d Box action) of B × L rows goes
through ``LearnerGroup.update`` exactly as in training. The learner groups are built side by side
and their updates alternate one by one, so load drifts on a shared machine hit all alike; the
table shows the median wall seconds and the median of the per-pair ratios against the
in-process learner. On a machine with fewer free cores than learners the two-learner row
measures the contention, not the scaling.

Usage::

    python benchmarks/dreamer_learners.py --size small --repeats 5
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
import ray  # noqa: E402
import torch  # noqa: E402
from ray.rllib.core import DEFAULT_MODULE_ID  # noqa: E402
from ray.rllib.policy.sample_batch import SampleBatch  # noqa: E402
from ray.rllib.utils.metrics import NUM_ENV_STEPS_SAMPLED_LIFETIME  # noqa: E402

from auv_ray.algorithms.dreamerv2 import DreamerV2Config  # noqa: E402
from auv_ray.algorithms.dreamerv2.loss_config import PRECISIONS  # noqa: E402

OBS_SPACE = gym.spaces.Box(-1.0, 1.0, (3,), np.float32)
ACTION_SPACE = gym.spaces.Box(-1.0, 1.0, (1,), np.float32)


def make_batch(batch: int, length: int, seed: int = 0) -> SampleBatch:
    rng = np.random.default_rng(seed)
    is_first = np.zeros((batch, length), np.float32)
    is_first[:, 0] = 1.0
    sample = {
        "obs": rng.normal(size=(batch, length, 3)).astype(np.float32),
        "prev_actions": rng.uniform(-1, 1, (batch, length, 1)).astype(np.float32),
        "rewards": rng.normal(size=(batch, length)).astype(np.float32),
        "is_first": is_first,
        "is_terminated": np.zeros((batch, length), np.float32),
    }
    return SampleBatch(sample).as_multi_agent()


def learner_group(num_learners: int, args):
    config = (
        DreamerV2Config()
        .environment(observation_space=OBS_SPACE, action_space=ACTION_SPACE)
        .training(
            model_size=args.size,
            batch_size_B=args.batch,
            batch_length_L=args.length,
            horizon_H=args.horizon,
            prefill_steps=args.batch * args.length,
            torch_num_threads=args.threads,
            precision=args.precision,
        )
        .learners(num_learners=num_learners)
        .debugging(seed=0)
    )
    return config.build_learner_group(spaces={DEFAULT_MODULE_ID: (OBS_SPACE, ACTION_SPACE)})


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--size", default="small")
    parser.add_argument("--batch", type=int, default=16)
    parser.add_argument("--length", type=int, default=50)
    parser.add_argument("--horizon", type=int, default=15)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--threads", type=int, default=1, help="torch threads per learner")
    parser.add_argument("--precision", choices=PRECISIONS, default="float32")
    args = parser.parse_args()
    if args.batch % 2:
        parser.error(f"--batch must be even (two learners take half each), got {args.batch}")
    torch.set_num_threads(args.threads)
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        groups = {n: learner_group(n, args) for n in (0, 2)}
        batch = make_batch(args.batch, args.length)
        timesteps = {NUM_ENV_STEPS_SAMPLED_LIFETIME: 0}
        for group in groups.values():
            group.update(batch=batch, timesteps=timesteps)  # warm-up
        times: dict[int, list[float]] = {n: [] for n in groups}
        loads = [os.getloadavg()[0]]
        for _ in range(args.repeats):
            for n, group in groups.items():
                start = time.perf_counter()
                group.update(batch=batch, timesteps=timesteps)
                times[n].append(time.perf_counter() - start)
        loads.append(os.getloadavg()[0])
        for group in groups.values():
            group.shutdown()
    finally:
        ray.shutdown()
    print(
        f"\n{args.size}, {args.precision}, B={args.batch} L={args.length} H={args.horizon}, "
        f"{args.threads} torch "
        f"thread(s) per learner, {args.repeats} interleaved repeats, load average "
        f"{loads[0]:.1f} → {loads[1]:.1f}"
    )
    print("| learners | s/update (wall) | replayed steps/s | time vs in-process |")
    print("|---|---|---|---|")
    labels = {0: "1 (in-process, num_learners=0)", 2: "2 (remote, DDP, B/2 each)"}
    for n, values in times.items():
        median = statistics.median(values)
        ratio = statistics.median(t / t0 for t, t0 in zip(values, times[0], strict=True))
        steps = args.batch * args.length / median
        print(f"| {labels[n]} | {median:.3f} | {steps:.0f} | {ratio:.2f} |")


if __name__ == "__main__":
    main()
