"""Starting or joining Ray: an embedded local instance by default, an existing cluster by address.

An unreachable address fails fast: the GCS port is probed with a short socket timeout before
``ray.init`` (which would otherwise retry for about a minute).
"""

from __future__ import annotations

import logging
import os
import socket
from typing import Any

from auv_ray.experiments.threads import TORCH_THREADS_ENV, torch_threads

# Environment every Ray worker process gets (thread limits, headless pygame, no telemetry); the
# torch thread count (``$AUV_RAY_TORCH_THREADS``) is added when Ray starts.
WORKER_ENV_VARS = {
    "OMP_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
    "SDL_VIDEODRIVER": "dummy",
    "SDL_AUDIODRIVER": "dummy",
    "PYGAME_HIDE_SUPPORT_PROMPT": "1",
    "RAY_USAGE_STATS_ENABLED": "0",
}
PROBE_TIMEOUT_S = 3.0
DEFAULT_GCS_PORT = 6379


class ClusterUnreachableError(ConnectionError):
    """The Ray address given cannot be reached (or refuses this client)."""


def _refused_for_token(error: BaseException | None) -> bool:
    """Whether ``error`` (or an error it was raised from) is Ray's token-authentication refusal."""
    from ray.exceptions import AuthenticationError

    while error is not None:
        if isinstance(error, AuthenticationError) or "InvalidAuthToken" in str(error):
            return True
        error = error.__cause__ or error.__context__
    return False


def parse_address(address: str) -> tuple[str, int]:
    """(host, port) of a Ray address such as ``10.0.0.5:6379`` or ``ray://head:10001``."""
    bare = address.split("://", 1)[-1].rstrip("/")
    host, sep, port = bare.rpartition(":")
    if not sep:
        return bare, DEFAULT_GCS_PORT
    if not port.isdigit() or not host:
        raise ClusterUnreachableError(
            f"cannot parse Ray address '{address}': expected HOST:PORT (e.g. 10.0.0.5:6379) "
            "or ray://HOST:PORT"
        )
    return host, int(port)


def probe_address(address: str, timeout_s: float = PROBE_TIMEOUT_S) -> None:
    """Raise :class:`ClusterUnreachableError` unless a TCP connection to ``address`` opens."""
    host, port = parse_address(address)
    try:
        with socket.create_connection((host, port), timeout=timeout_s):
            return
    except OSError as error:
        raise ClusterUnreachableError(
            f"Ray cluster at '{address}' is unreachable ({error.strerror or error}); "
            "check --address / RAY_ADDRESS and that the head node is running"
        ) from None


def resolve_address(address: str | None) -> str | None:
    """The cluster to join: ``address``, else ``$RAY_ADDRESS``, else None (start a local Ray)."""
    return address or os.environ.get("RAY_ADDRESS") or None


def start_ray(address: str | None, *, num_cpus: int | None = None) -> dict[str, Any]:
    """Join ``address`` (probed first) or start a local Ray sized to the machine.

    Returns the cluster's resources.
    """
    import ray

    if ray.is_initialized():
        return ray.cluster_resources()
    runtime_env = {"env_vars": {**WORKER_ENV_VARS, TORCH_THREADS_ENV: str(torch_threads())}}
    if address and address != "auto":
        probe_address(address)
    if address:
        try:
            ray.init(address=address, runtime_env=runtime_env, logging_level=logging.WARNING)
        except (ConnectionError, RuntimeError) as error:
            if not _refused_for_token(error):
                raise
            raise ClusterUnreachableError(
                f"Ray cluster at '{address}' refused this client: it requires token "
                "authentication; set RAY_AUTH_MODE=token and the cluster's token in "
                "RAY_AUTH_TOKEN (or RAY_AUTH_TOKEN_PATH, default ~/.ray/auth_token)"
            ) from None
    else:
        os.environ.pop("RAY_ADDRESS", None)
        ray.init(
            num_cpus=num_cpus,
            include_dashboard=False,
            runtime_env=runtime_env,
            logging_level=logging.WARNING,
        )
    return ray.cluster_resources()
