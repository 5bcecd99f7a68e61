"""What a measured figure was measured on, for the JSON every tool writes beside it."""

from __future__ import annotations

import os
import platform
from pathlib import Path


def machine() -> dict:
    """The CPU's model name, the core count and the Python version."""
    cpu = platform.processor() or ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cpu": cpu, "cores": os.cpu_count(), "python": platform.python_version()}
