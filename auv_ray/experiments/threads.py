"""The torch thread count of every process that runs a policy or a model (workers, tools).

One intra-op thread by default, or ``$AUV_RAY_TORCH_THREADS``: with several processes per core,
torch's default of one thread per core oversubscribes the CPUs, which costs 20x on 2 cores. Two
threads pay where one trial has a 2-core machine to itself (docs/update_speed.md, "The second
core").
:func:`auv_ray.experiments.cluster.start_ray` passes the value on to every Ray worker, on a
cluster too.
"""

from __future__ import annotations

import os

TORCH_THREADS_ENV = "AUV_RAY_TORCH_THREADS"


def torch_threads() -> int:
    """The intra-op thread count to use: ``$AUV_RAY_TORCH_THREADS`` (an integer >= 1) or 1."""
    raw = os.environ.get(TORCH_THREADS_ENV, "1")
    try:
        threads = int(raw)
    except ValueError:
        threads = 0
    if threads < 1:
        raise ValueError(
            f"{TORCH_THREADS_ENV}={raw!r} must be an integer >= 1 (torch threads per process)"
        )
    return threads


def limit_torch_threads() -> None:
    """Set torch's intra-op thread count to :func:`torch_threads`."""
    import torch

    torch.set_num_threads(torch_threads())
