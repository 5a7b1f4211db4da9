"""A short DreamerV2 ``train()`` of the thesis image configuration on one CUDA GPU.

``auv_ray/PathFollowing-v0`` with its default 64×64×3 image + dense observation, the ``thesis``
model, B = L = 50, H = 15, the learner in-process on the GPU (``num_gpus_per_learner=1``), one
EnvRunner in-process. After ``--iterations`` training iterations (random prefill, then updates) it
times ``--updates`` further learner updates on replayed batches and prints seconds per update,
replayed steps per second and the peak GPU memory that torch allocated.

``--device cpu`` (with a smaller ``--size``/``--batch``) runs the same path on the CPU as a dry run.

Usage::

    python benchmarks/dreamer_gpu_train.py                      # thesis, image, CUDA
    python benchmarks/dreamer_gpu_train.py --precision bfloat16 # the same in mixed precision
    python benchmarks/dreamer_gpu_train.py --device cpu --size nano --batch 4 --length 8 \\
        --prefill 64 --iterations 1 --updates 2
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
os.environ.setdefault("WANDB_MODE", "disabled")

import ray  # noqa: E402
import torch  # noqa: E402
from ray.rllib.policy.sample_batch import SampleBatch  # noqa: E402
from ray.rllib.utils.metrics import NUM_ENV_STEPS_SAMPLED_LIFETIME  # noqa: E402

from auv_ray.algorithms.dreamerv2 import DreamerV2Config  # noqa: E402
from auv_ray.algorithms.dreamerv2.dreamerv2 import flatten_batch  # noqa: E402
from auv_ray.algorithms.dreamerv2.loss_config import PRECISIONS  # noqa: E402
from auv_ray.experiments.environments import register_experiment_env  # noqa: E402


def build(args):
    env = register_experiment_env(args.env)
    return (
        DreamerV2Config()
        .environment(env, env_config={})
        .env_runners(num_env_runners=0, rollout_fragment_length=50)
        .learners(num_learners=0, num_gpus_per_learner=1 if args.device == "cuda" else 0)
        .training(
            model_size=args.size,
            batch_size_B=args.batch,
            batch_length_L=args.length,
            horizon_H=15,
            prefill_steps=args.prefill,
            train_every=10,
            precision=args.precision,
        )
        .reporting(min_sample_timesteps_per_iteration=100)
        .debugging(seed=0)
        .build_algo()
    )


def time_updates(algo, count: int, device: str) -> list[float]:
    seconds = []
    for _ in range(count):
        sample = algo.replay_buffer.sample(algo.config.batch_size_B, algo.config.batch_length_L)
        batch = SampleBatch(flatten_batch(sample)).as_multi_agent()
        start = time.perf_counter()
        algo.learner_group.update(batch=batch, timesteps={NUM_ENV_STEPS_SAMPLED_LIFETIME: 0})
        if device == "cuda":
            torch.cuda.synchronize()
        seconds.append(time.perf_counter() - start)
    return seconds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--env", default="auv_ray/PathFollowing-v0")
    parser.add_argument("--size", default="thesis")
    parser.add_argument("--batch", type=int, default=50)
    parser.add_argument("--length", type=int, default=50)
    parser.add_argument("--prefill", type=int, default=2500)
    parser.add_argument("--iterations", type=int, default=3)
    parser.add_argument("--updates", type=int, default=10)
    parser.add_argument("--device", choices=("cuda", "cpu"), default="cuda")
    parser.add_argument("--precision", choices=PRECISIONS, default="float32")
    args = parser.parse_args()
    if args.device == "cuda" and not torch.cuda.is_available():
        parser.error("--device cuda: torch sees no CUDA device")
    if args.prefill < args.batch * args.length:
        parser.error(f"--prefill must be >= batch·length = {args.batch * args.length}")
    ray.init(num_cpus=2, num_gpus=1 if args.device == "cuda" else 0, include_dashboard=False)
    try:
        algo = build(args)
        start = time.perf_counter()
        for _ in range(args.iterations):
            result = algo.train()
        train_s = time.perf_counter() - start
        if args.device == "cuda":
            torch.cuda.reset_peak_memory_stats()
        seconds = time_updates(algo, args.updates, args.device)
        peak = torch.cuda.max_memory_allocated() / 2**30 if args.device == "cuda" else None
        algo.stop()
    finally:
        ray.shutdown()
    name = torch.cuda.get_device_name() if args.device == "cuda" else "cpu"
    median = statistics.median(seconds)
    print(
        f"\n{args.env}, {args.size}, {args.precision}, B={args.batch} L={args.length} H=15 on "
        f"{name}: "
        f"{args.iterations} train() iterations in {train_s:.1f} s "
        f"({result.get('num_updates_lifetime', '?')} updates so far)"
    )
    print(
        f"s/update {median:.3f} (median of {args.updates}), "
        f"replayed steps/s {args.batch * args.length / median:.0f}"
        + (f", peak GPU memory {peak:.2f} GiB" if peak is not None else "")
    )


if __name__ == "__main__":
    main()
