"""The rollout backend a config names (``train.rollout``): inline, process (majppo.rollout) or ray
(majppo.ray_backend, built on rollout's pool). Above both, so neither imports the other's way back."""

from __future__ import annotations

import os

from .config import Config
from .ray_backend import RayBackend  # imports ray itself only when a RayBackend is built
from .rollout import InlineBackend, ProcessBackend, RolloutBackend


def make_backend(cfg: Config, record_state: bool = False, workers: int | None = None) -> RolloutBackend:
    if cfg.train.rollout == "inline":
        return InlineBackend(cfg, record_state)
    if cfg.train.rollout == "ray":  # optional extra: majppo[ray]; the module imports ray lazily
        return RayBackend(cfg, workers=workers, record_state=record_state)
    n = workers if workers is not None else cfg.train.workers
    n = n or os.cpu_count() or 1
    return ProcessBackend(cfg, n, record_state, mp_context=cfg.train.mp_context)
