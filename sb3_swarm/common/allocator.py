"""Keep freed memory in the process for the next batch (glibc): a training step allocates
tensors of megabytes, and glibc hands blocks that size back to the system when they are
freed, so every step pays page faults for memory it just had (measured: ReLU on a 10 MB
tensor 4.6 ms against 0.8 ms, LIA_MADDPG 5.2 against 7.6 swarm steps/s at N60-M10)."""

from __future__ import annotations

import ctypes
import ctypes.util
import os

#: glibc's ``mallopt`` parameters (malloc.h)
M_TRIM_THRESHOLD, M_MMAP_THRESHOLD = -1, -3
#: Blocks up to this size come from the heap, and the heap keeps this much free memory.
RETAINED_BYTES = 1 << 30
#: Set to 0 to leave the C allocator as it is.
ENV_SWITCH = "SB3_SWARM_RETAIN_MEMORY"

_done = False


def retain_freed_memory() -> bool:
    """Ask glibc to keep freed blocks up to ``RETAINED_BYTES`` for reuse instead of returning
    them to the system (once per process; a no-op off glibc or with ``SB3_SWARM_RETAIN_MEMORY=0``).
    The process's resident memory then stays near its peak, as with PyTorch's CUDA allocator.
    Returns whether the allocator is set so."""
    global _done
    if _done:
        return True
    if os.environ.get(ENV_SWITCH, "1") == "0":
        return False
    name = ctypes.util.find_library("c")
    try:
        libc = ctypes.CDLL(name)
        mallopt = libc.mallopt
    except (OSError, AttributeError, TypeError):
        return False
    _done = bool(mallopt(M_MMAP_THRESHOLD, RETAINED_BYTES)) \
        and bool(mallopt(M_TRIM_THRESHOLD, RETAINED_BYTES))
    return _done
