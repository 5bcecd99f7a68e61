"""Checkpoints: written atomically (temporary file + os.replace), RNG states included; read without
running code.

A checkpoint is read with ``torch.load(weights_only=True)``: tensors, containers and numbers, plus
the few other things a majppo checkpoint holds, allowed by name (``allowed_globals``: numpy arrays, dtypes and
scalars, for the normalisers' moments and numpy's RNG state, and ``majppo.policy.EnvSpec``). So a run
directory from someone else cannot run code when it is evaluated, replayed or resumed: a file that
holds anything else is refused (``CheckpointError``, naming what it holds) unless the caller trusts
it (``trust=True``, the commands' ``--trust-checkpoint``: plain pickle). Checkpoints written before
this rule hold the same things and load as they are.
"""

from __future__ import annotations

import contextlib
import io
import os
import pickle
import random
import warnings
from pathlib import Path

import numpy as np
import torch

LAST = "last.pt"
# what the trainer's payload holds besides torch's own types (majppo.trainer.Trainer.checkpoint)
REQUIRED_KEYS = ("iteration", "env_steps", "wall_time", "config", "env_spec", "learner", "rng")


class CheckpointError(Exception):
    """A checkpoint that is refused or cannot be read; the message starts with the file's path."""

    def __init__(self, path, reason: str):
        super().__init__(f"{path}: {reason}")
        self.path, self.reason = Path(path), reason


def _numpy_globals() -> list:
    """numpy's pickling functions and types. Its functions are allowed under the module names of numpy
    1 and 2 both, ``(function, "module.name")``: a checkpoint written with either loads with the other."""
    out: list = [np.ndarray, np.dtype]
    m = None
    for mod in ("numpy._core.multiarray", "numpy.core.multiarray"):
        with contextlib.suppress(ImportError, AttributeError):
            m = m or __import__(mod, fromlist=["_reconstruct"])
    if m is not None:
        for fn in (m._reconstruct, m.scalar):
            out += [(fn, f"{mod}.{fn.__name__}") for mod in ("numpy._core.multiarray", "numpy.core.multiarray")]
    dtypes = getattr(np, "dtypes", None)  # numpy >= 1.25 pickles some dtypes by their class
    if dtypes is not None:
        names = ("Float64DType", "Float32DType", "Int64DType", "Int32DType", "UInt32DType", "BoolDType")
        out += [getattr(dtypes, n) for n in names if hasattr(dtypes, n)]
    return out


def allowed_globals() -> list:
    from .policy import EnvSpec

    return _numpy_globals() + [EnvSpec]


_registered = False


def _allow_once() -> None:
    """Add allowed_globals() to torch's safe loader for the whole process. Not torch's safe_globals
    context: it swaps one process-wide list in and out, so two threads loading at once (the study's
    --jobs) would end each other's allowance mid-load."""
    global _registered
    if not _registered:
        torch.serialization.add_safe_globals(allowed_globals())
        _registered = True


def _names(objs) -> set[str]:
    return {o[1] if isinstance(o, tuple) else f"{o.__module__}.{o.__qualname__}" for o in objs}


def save_checkpoint(path: str | Path, payload: dict) -> None:
    """An interruption or a full disk leaves either the old file or the new one, never a torn one (the
    temporary file of a failed write is removed)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    buf = io.BytesIO()
    torch.save(payload, buf)  # in memory: torch's zip writer turns a failed write into a RuntimeError
    try:
        with open(tmp, "wb") as f:
            f.write(buf.getbuffer())
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except OSError as e:
        tmp.unlink(missing_ok=True)
        if e.filename is None:  # a failed write() names no file: this one is
            raise OSError(e.errno, e.strerror, str(path)) from e
        raise
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def _pickle_globals(path: Path) -> set[str]:
    """The module.name of every global a checkpoint's pickle names, read from its opcodes (nothing
    runs); empty if the file is not a zip of torch.save."""
    import pickletools
    import zipfile

    try:
        with zipfile.ZipFile(path) as z:
            data = z.read(next(n for n in z.namelist() if n.endswith("/data.pkl") or n == "data.pkl"))
        found, pushed, memo = set(), [], {}  # pushed: the value of each push (a string, else None)
        for op, arg, _ in pickletools.genops(data):
            if op.name in ("GLOBAL", "INST"):
                found.add(arg.replace(" ", "."))
            elif op.name == "STACK_GLOBAL" and len(pushed) >= 2 and None not in pushed[-2:]:
                found.add(f"{pushed[-2]}.{pushed[-1]}")
            elif op.name == "MEMOIZE":
                memo[len(memo)] = pushed[-1] if pushed else None
            elif op.name in ("BINPUT", "LONG_BINPUT", "PUT"):
                memo[arg] = pushed[-1] if pushed else None
            elif op.name in ("BINGET", "LONG_BINGET", "GET"):
                pushed.append(memo.get(arg))
            else:
                pushed.append(arg if isinstance(arg, str) else None)
        return found
    except Exception:  # not a zip, no data.pkl, a torn pickle: nothing to name
        return set()


def _torch_allowed() -> set[str]:
    """The globals torch's safe loader reads by itself (tensors, storages, OrderedDict, ...)."""
    try:
        from torch._weights_only_unpickler import _get_allowed_globals

        return set(_get_allowed_globals())
    except Exception:  # a private function: without it, torch's own names are simply not left out
        return set()


def _unsafe_held(path: Path, torch_message: str) -> str:
    """What a refused file holds outside allowed_globals(), else why torch's safe loader refused it."""
    held = _pickle_globals(path) - _names(allowed_globals()) - _torch_allowed()
    if held:
        return ", ".join(sorted(held))
    why = torch_message.split("WeightsUnpickler error:")[-1].split("Check the documentation")[0]
    return "a pickle torch's safe loader does not read (" + " ".join(why.split())[:160] + ")"


def load_checkpoint(path: str | Path, trust: bool = False) -> dict:
    """The payload of a checkpoint written by majppo.trainer, read without running code from it unless
    ``trust``; CheckpointError if it is refused, unreadable or not a majppo checkpoint."""
    import zipfile

    path = Path(path)
    if not path.is_file():
        raise CheckpointError(path, "no such file")
    if not trust and not zipfile.is_zipfile(path):  # torch.save's format, which the trainer has always written
        raise CheckpointError(path, "not a readable checkpoint (not a zip archive of torch.save)")
    try:
        if trust:
            ck = torch.load(path, map_location="cpu", weights_only=False)
        else:
            _allow_once()
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # torch's note on a pickle protocol: the refusal says it all
                ck = torch.load(path, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError as e:
        if trust:
            raise CheckpointError(path, f"not a readable checkpoint ({' '.join(str(e).split())[:200]})") from None
        what = _unsafe_held(path, str(e))
        raise CheckpointError(
            path,
            f"refused: it holds {what}, which a majppo checkpoint does not; "
            "it could run code when loaded (--trust-checkpoint loads it if you trust who wrote it)",
        ) from None
    except OSError as e:
        raise CheckpointError(path, f"cannot read it: {e.strerror or e}") from None
    except Exception as e:  # not a zip or a pickle, truncated: torch's loaders fail in many ways
        raise CheckpointError(
            path, f"not a readable checkpoint ({type(e).__name__}: {' '.join(str(e).split())[:200]})"
        ) from None
    check_payload(path, ck)
    return ck


def check_payload(path, ck) -> None:
    """The keys and types the trainer writes, so that a wrong file is named here and not by a KeyError
    deep in a load_state_dict."""
    from .policy import EnvSpec

    if not isinstance(ck, dict):
        raise CheckpointError(path, f"not a majppo checkpoint (it holds a {type(ck).__name__}, not a mapping)")
    missing = [k for k in REQUIRED_KEYS if k not in ck]
    if missing:
        raise CheckpointError(path, f"not a majppo checkpoint (no {', '.join(missing)})")
    types = {"config": dict, "env_spec": EnvSpec, "learner": dict, "rng": dict, "iteration": int}
    for k, tp in types.items():
        if not isinstance(ck[k], tp) or (tp is int and isinstance(ck[k], bool)):
            raise CheckpointError(path, f"not a majppo checkpoint ({k} is a {type(ck[k]).__name__})")


def rng_states() -> dict:
    return {"torch": torch.get_rng_state(), "numpy": np.random.get_state(), "python": random.getstate()}


def set_rng_states(d: dict) -> None:
    torch.set_rng_state(d["torch"])
    np.random.set_state(d["numpy"])
    random.setstate(d["python"])


def checkpoint_dir(run_dir: str | Path) -> Path:
    return Path(run_dir) / "checkpoints"


def latest_checkpoint(run_dir: str | Path) -> Path | None:
    p = checkpoint_dir(run_dir) / LAST
    return p if p.exists() else None
