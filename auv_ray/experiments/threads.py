"""The torch thread count of every process that runs a policy or a model (workers, tools).

One intra-op thread by default, or ``$AUV_RAY_TORCH_THREADS``: with several processes per core,
torch's default of one thread per core oversubscribes the CPUs, which costs 20x on 2 cores.
"""

from __future__ import annotations

import os

TORCH_THREADS_ENV = "AUV_RAY_TORCH_THREADS"


def torch_threads() -> int:
    """The intra-op thread count to use: ``$AUV_RAY_TORCH_THREADS`` or 1."""
    return int(os.environ.get(TORCH_THREADS_ENV, "1"))


def limit_torch_threads() -> None:
    """Set torch's intra-op thread count to :func:`torch_threads`."""
    import torch

    torch.set_num_threads(torch_threads())
