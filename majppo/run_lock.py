"""One trainer per run directory: an exclusive lock on RUN_DIR/train.lock, held while it trains.

The lock is ``flock``'s, so it ends with the process that holds it however that process ends (a kill
included) and a lock file left behind holds nothing; the file says which process took it last, for
the refusal's message.
"""

from __future__ import annotations

import fcntl
import os
from pathlib import Path

LOCK_FILE = "train.lock"


class RunBusyError(RuntimeError):
    """Another process is training in this run directory."""


class RunLock:
    def __init__(self, run_dir: str | Path):
        self.path = Path(run_dir) / LOCK_FILE
        self._f = open(self.path, "a+")  # held open for the run's life: the lock is the open file
        try:
            fcntl.flock(self._f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            self._f.seek(0)
            holder = self._f.read().strip() or "unknown"
            self._f.close()
            raise RunBusyError(
                f"{run_dir} is being written by another trainer (pid {holder}, {self.path}); "
                "wait for it to end or use another --out"
            ) from None
        try:  # who holds it, for another trainer's message; a full disk does not stop the run here
            self._f.seek(0)
            self._f.truncate()
            self._f.write(f"{os.getpid()}\n")
            self._f.flush()
        except OSError:
            pass

    def release(self) -> None:
        if not self._f.closed:
            fcntl.flock(self._f, fcntl.LOCK_UN)
            self._f.close()
