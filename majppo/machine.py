"""What a measured figure was measured on, for the JSON every tool writes beside it."""

from __future__ import annotations

import os
import platform
from pathlib import Path


def machine() -> dict:
    """The CPU's model name, the core count and the Python version; on Linux also the CPU's family,
    model and stepping (``cpu_id``): virtual machines may show one model name for CPUs whose
    numerical kernels (LAPACK's, picked per CPU) give other last bits, hence other episodes."""
    cpu, ident = platform.processor() or "", {}
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            key, _, value = (part.strip() for part in line.partition(":"))
            if key in ("model name", "cpu family", "model", "stepping"):
                ident.setdefault(key, value)
            if not line.strip():  # the first processor's block is enough
                break
    except OSError:
        pass
    out = {"cpu": ident.get("model name", cpu), "cores": os.cpu_count(), "python": platform.python_version()}
    if {"cpu family", "model", "stepping"} <= ident.keys():
        out["cpu_id"] = f"family {ident['cpu family']} model {ident['model']} stepping {ident['stepping']}"
    return out


def machine_name(m: dict) -> str:
    """A machine as the tables name it."""
    ident = f" ({m['cpu_id']})" if m.get("cpu_id") else ""
    return f"{m['cpu']}{ident}, {m['cores']} cores"
