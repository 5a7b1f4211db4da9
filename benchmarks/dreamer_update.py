"""Seconds per DreamerV2 gradient update, where the time goes, and RLlib's DreamerV3 beside it.

One update = world-model + actor + critic losses, a backward pass per optimizer, global-norm
clipping at 100 and three fused Adam steps, as in the learner, on a fixed random batch B × L with
imagination horizon H. Two observation kinds:

* ``vector`` — a Pendulum-shaped batch: 3-dim vector observation, 1-d Box action;
* ``image`` — 64×64×3 image + 7-dim dense observation, 2-d Box action.

Each row times our update against RLlib's own DreamerV3 ``Learner.update`` on the same batch shape
(its encoder takes one key, so for ``image`` it gets the image only), at the RLlib model size
nearest in trainable parameters (actor + critic + world model, EMA copies excluded). The updates
alternate one by one in the same process and the speed-ups are medians of per-pair ratios: on a
shared machine the absolute seconds drift with the load, the ratios much less. ``per param`` is
the speed-up in seconds per update per million parameters.

``--bf16`` adds our update with ``precision="bfloat16"`` (matrix products in bfloat16 under
autocast, everything else float32) as another contender, interleaved with the float32 one, so its
speed-up is measured in the same run; it too is compared with RLlib (which stays float32).

``--baseline-tree DIR`` adds a third contender: the same update built from another checkout of
this repository (e.g. a ``git worktree`` of an older commit), interleaved with the rest, so that a
change is measured as a ratio against its predecessor in one run. The baseline runs its own
default precision (float32); with ``--bf16`` the table also gives bfloat16 against it.

The process keeps freed heap memory for reuse as the DreamerV2 learner does
(``keep_freed_memory``, glibc ``mallopt``), unless ``--heap default``; the setting is
process-wide, so every contender in a run has the same one.

The per-part table comes from one ``torch.profiler`` pass per row (after the timed updates):
milliseconds inside the model's ``dreamer/*`` ranges (encoder, RSSM posterior scan, decoder,
imagination loop, prediction heads) and the benchmark's own ones (per-optimizer backward,
clipping + Adam steps). ``python`` is the time inside those ranges that no torch operator
accounts for (interpreter and dispatch glue). The profiler's own overhead inflates the total a
little; read the shares, not the absolute milliseconds.

Usage::

    python benchmarks/dreamer_update.py                          # nano/small/thesis, both kinds
    python benchmarks/dreamer_update.py --sizes small --obs vector --repeats 5 --no-rllib
    python benchmarks/dreamer_update.py --baseline-tree /tmp/auv_ray_old --no-rllib
    python benchmarks/dreamer_update.py --sizes small thesis --bf16           # mixed precision
"""

from __future__ import annotations

import argparse
import importlib
import logging
import os
import statistics
import sys
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
import torch  # noqa: E402
from torch.profiler import ProfilerActivity, profile, record_function  # noqa: E402

from auv_ray.algorithms.dreamerv2.heap_memory import keep_freed_memory  # noqa: E402

RLLIB_SIZES = ("nano", "micro", "mini", "XXS", "XS", "S")
OBS_KINDS = ("vector", "image")
LOSS_ORDER = ("actor", "critic", "world_model")
#: Profiler ranges reported per row, in display order (model ranges, then benchmark ranges).
PARTS = (
    ("encoder", "dreamer/encoder"),
    ("RSSM scan", "dreamer/rssm_scan"),
    ("decoder", "dreamer/decoder"),
    ("imagination", "dreamer/imagination"),
    ("heads", "dreamer/heads"),
    ("fwd other", None),
    ("bwd actor", "bench/backward_actor"),
    ("bwd critic", "bench/backward_critic"),
    ("bwd wm", "bench/backward_world_model"),
    ("optim", "bench/optimizer"),
    ("python", None),
)


def spaces(kind: str) -> tuple[gym.Space, gym.Space]:
    """(observation space, action space) of an observation kind."""
    if kind == "vector":
        return (
            gym.spaces.Box(-1.0, 1.0, (3,), np.float32),
            gym.spaces.Box(-1.0, 1.0, (1,), np.float32),
        )
    obs = gym.spaces.Dict(
        {
            "dense": gym.spaces.Box(-1.0, 1.0, (7,), np.float32),
            "image": gym.spaces.Box(0, 255, (64, 64, 3), np.uint8),
        }
    )
    return obs, gym.spaces.Box(-1.0, 1.0, (2,), np.float32)


def make_batch(kind: str, batch: int, length: int, seed: int = 0, device: str = "cpu") -> dict:
    """Random replay batch in the DreamerV2 alignment (is_first at the window start)."""
    gen = torch.Generator().manual_seed(seed)
    obs_space, action_space = spaces(kind)
    action_dim = action_space.shape[0]
    is_first = torch.zeros(batch, length)
    is_first[:, 0] = 1.0
    prev_actions = torch.rand(batch, length, action_dim, generator=gen) * 2 - 1
    prev_actions[:, 0] = 0.0
    if kind == "vector":
        obs = torch.randn(batch, length, 3, generator=gen)
    else:
        obs = {
            "dense": torch.randn(batch, length, 7, generator=gen),
            "image": torch.randint(
                0, 256, (batch, length, 64, 64, 3), generator=gen, dtype=torch.uint8
            ),
        }
    out = {
        "obs": obs,
        "prev_actions": prev_actions,
        "rewards": torch.randn(batch, length, generator=gen),
        "is_first": is_first,
        "is_terminated": torch.zeros(batch, length),
    }
    return _to(out, device)


def _to(tree, device: str):
    if isinstance(tree, dict):
        return {k: _to(v, device) for k, v in tree.items()}
    return tree.to(device)


def load_model_class(tree: str | None):
    """``DreamerV2Model`` from this checkout, or from the checkout at ``tree``.

    A class from another tree keeps references to its own modules, so after importing it the
    ``auv_ray`` entries are dropped from ``sys.modules`` and the current tree imports afresh.
    """
    if tree is None:
        return importlib.import_module("auv_ray.algorithms.dreamerv2.dreamer_model").DreamerV2Model
    saved_path = list(sys.path)
    saved_modules = {k: v for k, v in sys.modules.items() if k.split(".")[0] == "auv_ray"}
    for key in saved_modules:
        del sys.modules[key]
    sys.path.insert(0, os.path.abspath(tree))
    try:
        cls = importlib.import_module("auv_ray.algorithms.dreamerv2.dreamer_model").DreamerV2Model
    finally:
        sys.path[:] = saved_path
        for key in [k for k in sys.modules if k.split(".")[0] == "auv_ray"]:
            del sys.modules[key]
        sys.modules.update(saved_modules)
    return cls


def learner_uses_fused_adam(tree: str) -> bool:
    """Whether the DreamerV2 learner of the checkout at ``tree`` builds fused Adam optimizers
    (the learner of commits before that change stepped the plain, per-tensor Adam)."""
    path = os.path.join(tree, "auv_ray", "algorithms", "dreamerv2", "dreamerv2_learner.py")
    with open(path, encoding="utf-8") as source:
        return "fused=True" in source.read()


def ours_update_fn(
    model_class,
    size: str,
    kind: str,
    batch: dict,
    horizon: int,
    device="cpu",
    precision: str | None = None,
    fused_adam: bool = True,
):
    """(update function, parameter counts) for a model with three Adam optimizers, fused ones as
    the learner's unless ``fused_adam`` is False (an older tree's learner); ``precision`` None
    leaves the model's default (a baseline tree may not know the setting)."""
    obs_space, action_space = spaces(kind)
    model = model_class(obs_space, action_space, {"model_size": size, "seed": 0}).to(device)
    parts = {"world_model": model.world_model, "actor": model.actor, "critic": model.critic}
    lrs = {"world_model": 1e-4, "actor": 8e-5, "critic": 8e-5}
    optimizers = {
        name: torch.optim.Adam(module.parameters(), lr=lrs[name], eps=1e-5, fused=fused_adam)
        for name, module in parts.items()
    }
    params = {name: list(module.parameters()) for name, module in parts.items()}
    hyper = {"horizon": horizon}
    if precision is not None:
        hyper["precision"] = precision

    def update() -> None:
        with record_function("bench/forward"):
            losses, _ = model.compute_losses(batch, hyper)
        for index, name in enumerate(LOSS_ORDER):
            with record_function(f"bench/backward_{name}"):
                optimizers[name].zero_grad(set_to_none=True)
                losses[name].backward(inputs=params[name], retain_graph=index < 2)
        with record_function("bench/optimizer"):
            for name in parts:
                torch.nn.utils.clip_grad_norm_(params[name], 100.0)
                optimizers[name].step()

    return update, model.parameter_counts()


def time_interleaved(fns: dict, repeats: int, warmup: int, clock=time.process_time) -> dict:
    """Seconds per call of each function by ``clock``, alternating between them so that load
    drifts on a shared machine hit all of them alike."""
    for _ in range(warmup):
        for fn in fns.values():
            fn()
    times: dict[str, list[float]] = {name: [] for name in fns}
    for _ in range(repeats):
        for name, fn in fns.items():
            start = clock()
            fn()
            times[name].append(clock() - start)
    return times


def profile_parts(update) -> dict[str, float]:
    """Milliseconds per part of one profiled update (see the module docstring)."""
    with profile(activities=[ProfilerActivity.CPU]) as prof:
        start = time.perf_counter()
        update()
        wall_ms = (time.perf_counter() - start) * 1e3
    events = prof.events()
    total: dict[str, float] = {}
    glue_us = 0.0
    for event in events:
        if event.name.startswith(("dreamer/", "bench/")):
            total[event.name] = total.get(event.name, 0.0) + event.cpu_time_total
            glue_us += event.self_cpu_time_total
    out = {label: total.get(name, 0.0) / 1e3 for label, name in PARTS if name is not None}
    inner = sum(out[k] for k in ("encoder", "RSSM scan", "decoder", "imagination", "heads"))
    # Heads run inside the imagination range only through the actor; ours are outside it.
    out["fwd other"] = max(0.0, total.get("bench/forward", 0.0) / 1e3 - inner)
    out["python"] = glue_us / 1e3
    out["total"] = wall_ms
    return out


def rllib_learner(kind: str, size: str, batch_size: int, length: int, horizon: int, device="cpu"):
    """RLlib DreamerV3 TorchLearner built locally (no Ray workers), on ``device``."""
    from ray.rllib.algorithms.dreamerv3 import DreamerV3Config

    obs_space, action_space = spaces(kind)
    if kind == "image":
        obs_space = gym.spaces.Box(-1.0, 1.0, (64, 64, 3), np.float32)
    config = (
        DreamerV3Config()
        .framework("torch")
        .environment(observation_space=obs_space, action_space=action_space)
        .training(
            model_size=size, batch_size_B=batch_size, batch_length_T=length, horizon_H=horizon
        )
        .reporting(
            report_images_and_videos=False,
            report_dream_data=False,
            report_individual_batch_item_stats=False,
        )
        .learners(num_learners=0, num_gpus_per_learner=1 if device == "cuda" else 0)
        .env_runners(num_env_runners=0)
    )
    return config.build_learner()


def rllib_param_count(learner) -> int:
    from ray.rllib.core import DEFAULT_MODULE_ID

    module = learner.module[DEFAULT_MODULE_ID]
    return sum(p.numel() for name, p in module.named_parameters() if "ema" not in name)


def nearest_rllib(kind: str, params: int, args, cache: dict):
    """(size name, parameter count, learner) of the RLlib size nearest to ``params``."""
    counts = cache.setdefault(kind, {})
    for size in args.rllib_sizes:
        if size not in counts:
            learner = rllib_learner(kind, size, args.batch, args.length, args.horizon)
            counts[size] = rllib_param_count(learner)
            del learner
    size = min(counts, key=lambda k: abs(counts[k] - params))
    learner = rllib_learner(kind, size, args.batch, args.length, args.horizon, args.device)
    return size, counts[size], learner


def rllib_update_fn(learner, kind: str, batch_size: int, length: int):
    """Update function feeding RLlib's DreamerV3 learner a fixed random [B, T] batch."""
    from ray.rllib.core import DEFAULT_MODULE_ID
    from ray.rllib.policy.sample_batch import MultiAgentBatch, SampleBatch
    from ray.rllib.utils.metrics import NUM_ENV_STEPS_SAMPLED_LIFETIME

    rng = np.random.default_rng(0)
    obs_shape = (3,) if kind == "vector" else (64, 64, 3)
    action_dim = 1 if kind == "vector" else 2
    is_first = np.zeros((batch_size, length), np.float32)
    is_first[:, 0] = 1.0
    sample = {
        "obs": rng.uniform(-1, 1, (batch_size, length, *obs_shape)).astype(np.float32),
        "actions": rng.uniform(-1, 1, (batch_size, length, action_dim)).astype(np.float32),
        "rewards": rng.normal(size=(batch_size, length)).astype(np.float32),
        "is_first": is_first,
        "is_terminated": np.zeros((batch_size, length), np.float32),
    }
    ma_batch = MultiAgentBatch({DEFAULT_MODULE_ID: SampleBatch(sample)}, batch_size * length)

    def update() -> None:
        learner.update(batch=ma_batch, timesteps={NUM_ENV_STEPS_SAMPLED_LIFETIME: 1})

    return update


def median_ratio(numerators: list[float], denominators: list[float]) -> float:
    return statistics.median(n / d for n, d in zip(numerators, denominators, strict=True))


def run_row(size: str, kind: str, args, classes: dict, rllib_cache: dict) -> dict:
    """Times one (preset, observation kind) row and profiles our update once."""
    batch = make_batch(kind, args.batch, args.length, device=args.device)
    fns, row = {}, {"size": size, "kind": kind}
    for name, (cls, fused_adam) in classes.items():
        fns[name], counts = ours_update_fn(
            cls, size, kind, batch, args.horizon, args.device, fused_adam=fused_adam
        )
        if name == "ours":
            row.update(params=counts["total"], wm_params=counts["world_model"])
    if args.bf16:
        fns["bf16"], _ = ours_update_fn(
            classes["ours"][0], size, kind, batch, args.horizon, args.device, "bfloat16"
        )
    print(f"ours {size} {kind}: {row['params']:,} parameters", flush=True)
    if not args.no_rllib:
        nearest, count, learner = nearest_rllib(kind, row["params"], args, rllib_cache)
        fns["rllib"] = rllib_update_fn(learner, kind, args.batch, args.length)
        row.update(rllib_size=nearest, rllib_params=count)
    if args.device == "cuda":
        fns = {name: _synchronized(fn) for name, fn in fns.items()}
    load_before = os.getloadavg()[0]
    clock = time.perf_counter if args.clock == "wall" else time.process_time
    times = time_interleaved(fns, args.repeats, args.warmup, clock)
    if args.device == "cuda":
        row["peak_gib"] = _peak_gib(fns["ours"])
        if "bf16" in fns:
            row["bf16_peak_gib"] = _peak_gib(fns["bf16"])
    row["load"] = (load_before + os.getloadavg()[0]) / 2
    row.update(_ratios(times, row["params"], row.get("rllib_params")))
    if not args.no_profile:
        for name, key in (
            ("ours", "parts"),
            ("bf16", "bf16_parts"),
            ("baseline", "baseline_parts"),
        ):
            if name in fns:
                row[key] = profile_parts(fns[name])
    print({k: [round(t, 3) for t in v] for k, v in times.items()}, flush=True)
    return row


def _ratios(times: dict, params: int, rllib_params: int | None) -> dict:
    """Median seconds of each contender and the speed-ups (medians of per-pair ratios)."""
    out = {"s": statistics.median(times["ours"])}
    if "baseline" in times:
        out["baseline_s"] = statistics.median(times["baseline"])
        out["vs_baseline"] = median_ratio(times["baseline"], times["ours"])
    if "bf16" in times:
        out["bf16_s"] = statistics.median(times["bf16"])
        out["bf16_speedup"] = median_ratio(times["ours"], times["bf16"])
        if "baseline" in times:
            out["bf16_vs_baseline"] = median_ratio(times["baseline"], times["bf16"])
    if "rllib" in times:
        out["rllib_s"] = statistics.median(times["rllib"])
        for prefix, name in (("", "ours"), ("bf16_", "bf16")):
            if name in times:
                ratio = median_ratio(times["rllib"], times[name])
                out[f"{prefix}ratio"] = ratio
                out[f"{prefix}per_param"] = ratio * params / rllib_params
    return out


def _peak_gib(fn) -> float:
    torch.cuda.reset_peak_memory_stats()
    fn()
    return torch.cuda.max_memory_allocated() / 2**30


def _synchronized(fn):
    def call() -> None:
        fn()
        torch.cuda.synchronize()

    return call


def format_row(row: dict, steps: int) -> str:
    cells = [
        row["size"],
        row["kind"],
        f"{row['params'] / 1e6:.2f} M",
        f"{row['s']:.3f}",
        f"{steps / row['s']:.0f}",
    ]
    if "vs_baseline" in row:
        cells += [f"{row['baseline_s']:.3f}", f"{row['vs_baseline']:.2f}×"]
    if "rllib_s" in row:
        cells += [
            f"{row['rllib_size']} ({row['rllib_params'] / 1e6:.2f} M)",
            f"{row['rllib_s']:.3f}",
            f"{row['ratio']:.2f}×",
            f"{row['per_param']:.2f}×",
        ]
    if "bf16_s" in row:
        cells += [f"{row['bf16_s']:.3f}", f"{row['bf16_speedup']:.2f}×"]
        if "bf16_vs_baseline" in row:
            cells.append(f"{row['bf16_vs_baseline']:.2f}×")
        if "bf16_ratio" in row:
            cells += [f"{row['bf16_ratio']:.2f}×", f"{row['bf16_per_param']:.2f}×"]
    if "peak_gib" in row:
        cells.append(f"{row['peak_gib']:.2f}")
    if "bf16_peak_gib" in row:
        cells.append(f"{row['bf16_peak_gib']:.2f}")
    cells.append(f"{row['load']:.1f}")
    return "| " + " | ".join(cells) + " |"


def print_tables(rows: list[dict], args) -> None:
    steps = args.batch * args.length
    print()
    print(
        f"B={args.batch} L={args.length} H={args.horizon}, {args.device}, "
        f"torch threads {args.threads}, {args.clock} seconds, "
        f"heap {'keeps freed memory' if args.heap_kept else 'as the C library defaults'}, "
        f"{args.repeats} interleaved repeats after {args.warmup} warm-up; ratios = medians of "
        "per-repeat ratios; load = 1-min load average during the row"
    )
    header = _header(rows[0])
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for row in rows:
        print(format_row(row, steps))
    if "parts" not in rows[0]:
        return
    print()
    print("Where one update's time goes (ms in one profiled update; % of its total):")
    labels = [label for label, _ in PARTS]
    print("| preset | obs | code | " + " | ".join(labels) + " | total |")
    print("|" + "---|" * (len(labels) + 4))
    for row in rows:
        for code, key in (
            ("baseline", "baseline_parts"),
            ("ours", "parts"),
            ("bf16", "bf16_parts"),
        ):
            if key in row:
                print(_parts_row(row, code, row[key], labels))


def _header(row: dict) -> list[str]:
    """Column names of the timing table, in :func:`format_row`'s order."""
    header = ["preset", "obs", "params", "s/update", "replayed steps/s"]
    if "vs_baseline" in row:
        header += ["baseline s/update", "speed-up vs baseline"]
    if "rllib_s" in row:
        header += ["RLlib DV3 size (params)", "RLlib s/update", "speed-up", "per param"]
    if "bf16_s" in row:
        header += ["bf16 s/update", "bf16 vs float32"]
        if "bf16_vs_baseline" in row:
            header.append("bf16 vs baseline")
        if "bf16_ratio" in row:
            header += ["bf16 vs RLlib", "bf16 per param"]
    if "peak_gib" in row:
        header.append("peak GPU memory [GiB]")
    if "bf16_peak_gib" in row:
        header.append("bf16 peak GPU memory [GiB]")
    header.append("load avg")
    return header


def _parts_row(row: dict, code: str, parts: dict, labels: list[str]) -> str:
    cells = [f"{parts[k]:.0f} ({100 * parts[k] / parts['total']:.0f} %)" for k in labels]
    lead = f"| {row['size']} | {row['kind']} | {code} | "
    return lead + " | ".join(cells) + f" | {parts['total']:.0f} |"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sizes", nargs="+", default=["nano", "small", "thesis"])
    parser.add_argument("--obs", nargs="+", default=list(OBS_KINDS), choices=OBS_KINDS)
    parser.add_argument("--batch", type=int, default=16)
    parser.add_argument("--length", type=int, default=50)
    parser.add_argument("--horizon", type=int, default=15)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--warmup", type=int, default=1)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument(
        "--clock",
        choices=("cpu", "wall"),
        default="cpu",
        help="cpu: process CPU seconds (robust to other jobs on the machine; with one thread "
        "equal to the wall time of an idle machine); wall: elapsed seconds",
    )
    parser.add_argument("--device", choices=("cpu", "cuda"), default="cpu")
    parser.add_argument("--no-rllib", action="store_true", help="skip RLlib's DreamerV3")
    parser.add_argument("--no-profile", action="store_true", help="skip the per-part profile")
    parser.add_argument("--rllib-sizes", nargs="+", default=list(RLLIB_SIZES))
    parser.add_argument(
        "--bf16", action="store_true", help="also time our update in bfloat16 mixed precision"
    )
    parser.add_argument(
        "--baseline-tree", default=None, help="another checkout to time interleaved with ours"
    )
    parser.add_argument(
        "--heap",
        choices=("keep", "default"),
        default="keep",
        help="keep: the process keeps freed heap memory, as the DreamerV2 learner does "
        "(every contender gets it); default: the C library's own settings",
    )
    args = parser.parse_args()
    if args.threads < 1:
        parser.error(f"--threads must be >= 1, got {args.threads}")
    if args.device == "cuda":
        if not torch.cuda.is_available():
            parser.error("--device cuda: torch sees no CUDA device")
        args.clock, args.no_profile = "wall", True  # CPU seconds do not measure GPU work
    torch.set_num_threads(args.threads)
    args.heap_kept = args.heap == "keep" and keep_freed_memory()
    logging.basicConfig(level=logging.WARNING)
    classes = {"ours": (load_model_class(None), True)}
    if args.baseline_tree is not None:
        classes["baseline"] = (
            load_model_class(args.baseline_tree),
            learner_uses_fused_adam(args.baseline_tree),
        )
    rllib_cache: dict = {}
    rows = []
    for kind in args.obs:
        for size in args.sizes:
            rows.append(run_row(size, kind, args, classes, rllib_cache))
            print(format_row(rows[-1], args.batch * args.length), flush=True)
    print_tables(rows, args)


if __name__ == "__main__":
    main()
