"""The parent-death signal: a child process that must not outlive the process that started it (the
trainer's rollout workers, the study's training runs) asks the kernel for a signal when its parent
dies. Linux only (prctl); elsewhere the callers have their own watch."""

from __future__ import annotations

import ctypes
import sys

PR_SET_PDEATHSIG = 1  # <linux/prctl.h>


def set_parent_death_signal(sig: int) -> bool:
    """Have the kernel send `sig` to this process when its parent (the thread that forked it) dies.
    False where that is unavailable."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        zero = ctypes.c_ulong(0)
        return libc.prctl(PR_SET_PDEATHSIG, ctypes.c_ulong(sig), zero, zero, zero) == 0
    except (OSError, AttributeError):
        return False
