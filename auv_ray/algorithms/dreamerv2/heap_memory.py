"""Keep the memory that freed tensors leave for the next update (glibc ``mallopt``).

A DreamerV2 update allocates and frees the same few hundred MiB of activations every time. By
default glibc's ``malloc`` maps each block above its mmap threshold (128 KiB, raised on the fly
up to 32 MiB) straight from the kernel and unmaps it on ``free``, and returns the heap's free
top to the kernel once it exceeds the trim threshold. Every update then faults in fresh pages,
which the kernel zeroes first: about 25,000 minor page faults per bfloat16 ``small`` update on
CPU. With the mmap threshold at 1 GiB and the trim threshold at 2 GiB, freed blocks stay in the
heap and the next update reuses them; the resident size stays at the update's peak, which the
process reaches in every update anyway.

The setting is process-wide and lasts for the process's life. It does nothing where the C
library is not glibc (macOS, musl); the process then runs as before.
"""

from __future__ import annotations

import ctypes
import os

# From glibc's <malloc.h>.
_M_TRIM_THRESHOLD = -1
_M_MMAP_THRESHOLD = -3

#: Blocks below this size come from the heap (and are reused); larger ones are mapped.
MMAP_THRESHOLD_BYTES = 1 << 30
#: Older glibc versions refuse a threshold above half their heap size, 32 MiB on 64-bit systems.
FALLBACK_MMAP_THRESHOLD_BYTES = 32 << 20
#: The heap's free top is returned to the kernel only beyond this (``mallopt`` takes an int).
TRIM_THRESHOLD_BYTES = 2**31 - 1

_kept = False


def glibc_version() -> str | None:
    """``"2.36"`` for glibc, None for another C library or platform."""
    try:
        name, version = (os.confstr("CS_GNU_LIBC_VERSION") or "").split()
    except (AttributeError, ValueError, OSError):
        return None
    return version if name == "glibc" else None


def keep_freed_memory() -> bool:
    """Make this process's ``malloc`` keep freed blocks for reuse; True once it does.

    Idempotent. Returns False (and changes nothing) without glibc.
    """
    global _kept
    if _kept:
        return True
    if glibc_version() is None:
        return False
    mallopt = ctypes.CDLL(None).mallopt
    mallopt.argtypes = [ctypes.c_int, ctypes.c_int]
    mallopt.restype = ctypes.c_int
    mapped = mallopt(_M_MMAP_THRESHOLD, MMAP_THRESHOLD_BYTES) or mallopt(
        _M_MMAP_THRESHOLD, FALLBACK_MMAP_THRESHOLD_BYTES
    )
    _kept = bool(mapped and mallopt(_M_TRIM_THRESHOLD, TRIM_THRESHOLD_BYTES))
    return _kept


__all__ = ["keep_freed_memory", "glibc_version"]
