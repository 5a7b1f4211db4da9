"""keep_freed_memory: a block freed and allocated again is reused, not faulted in afresh."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from auv_ray.algorithms.dreamerv2 import heap_memory
from auv_ray.algorithms.dreamerv2.heap_memory import glibc_version, keep_freed_memory

BLOCK_MIB = 64

# Allocates, touches and frees a 64 MiB block, then counts the minor page faults of doing it
# again; prints {"kept": ..., "faults": ...}.
_REFAULT_SCRIPT = f"""
import ctypes, importlib.util, json, resource, sys
# The module alone, without its package (which imports torch and ray).
spec = importlib.util.spec_from_file_location("heap_memory", sys.argv[2])
heap_memory = importlib.util.module_from_spec(spec)
spec.loader.exec_module(heap_memory)
kept = heap_memory.keep_freed_memory() if sys.argv[1] == "keep" else False
libc = ctypes.CDLL(None)
libc.malloc.restype = ctypes.c_void_p
libc.free.argtypes = [ctypes.c_void_p]
size = {BLOCK_MIB} << 20

def touch_and_free():
    block = libc.malloc(size)
    ctypes.memset(block, 1, size)
    libc.free(block)

touch_and_free()
before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
touch_and_free()
faults = resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before
print(json.dumps({{"kept": kept, "faults": faults}}))
"""


def _refaults(mode: str) -> dict:
    done = subprocess.run(
        [sys.executable, "-c", _REFAULT_SCRIPT, mode, heap_memory.__file__],
        capture_output=True,
        text=True,
        check=True,
        timeout=60,
    )
    return json.loads(done.stdout)


@pytest.mark.skipif(glibc_version() is None, reason="mallopt is glibc's")
def test_freed_block_is_reused_without_page_faults():
    default = _refaults("default")
    kept = _refaults("keep")
    assert not default["kept"] and kept["kept"]
    # Kept: the second pass writes into pages the process already has (a few faults at most).
    # Default: the 64 MiB block is mapped afresh (16,384 small pages, or fewer huge ones).
    assert kept["faults"] < 64, kept
    assert default["faults"] > kept["faults"], (default, kept)


def test_keep_freed_memory_is_idempotent():
    first = keep_freed_memory()
    assert keep_freed_memory() == first
    assert first == (glibc_version() is not None)
