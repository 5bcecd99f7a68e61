"""Shared helpers of the majppo tests (toy env configurations)."""

from __future__ import annotations

import csv
import importlib.util
from pathlib import Path

from majppo.config import load_config
from majppo.metrics_log import TIMING_COLUMNS

ROOT = Path(__file__).parents[1]

TOY = [
    "env.factory=majppo.toy:ToyFormationEnv",
    "env.backend=numpy",
    "env.overrides={episode_len: 20}",
    "train.episodes_per_iteration=8",
    "train.checkpoint_every=1",
    "ppo.epochs=2",
    "ppo.minibatch_size=40",
    "ppo.lr=1e-3",
    "ppo.l2=0.0",
    "model.lstm_hidden=32",
    "model.fc_hidden=32",
    "train.rollout=inline",
    "train.workers=2",
    "train.inference_batch=4",
]


def toy_config(*extra: str):
    return load_config(None, TOY + list(extra))


def read_rows(path, drop=TIMING_COLUMNS):
    with open(path, newline="") as f:
        return [{k: v for k, v in r.items() if k not in drop} for r in csv.DictReader(f)]


def load_tool(name: str, folder: str = "tools"):
    """The module of tools/<name>.py, or of <folder>/<name>.py (experiments/: the scripts written
    for one experiment); they are scripts, not a package."""
    spec = importlib.util.spec_from_file_location(f"{folder}_{name}", ROOT / folder / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def train_twice(cfg, tmp_path) -> list[list[dict]]:
    """metrics.csv rows (timings aside) of two runs of cfg from scratch, in tmp_path/a and tmp_path/b."""
    from majppo.trainer import Trainer

    runs = []
    for name in ("a", "b"):
        t = Trainer(cfg, tmp_path / name, progress=False)
        t.train()
        t.close()
        runs.append(read_rows(tmp_path / name / "metrics.csv"))
    return runs


def fly(env, seed: int, action=(0.05, 0.0, 0.6)):
    """The states (steps, N, 12) of one episode of a FormationEnv from reset(seed), every agent
    commanding `action`."""
    import numpy as np

    env.reset(seed=seed)
    a, xs = np.array(action, np.float32), []
    while env.agents:
        env.step({agent: a for agent in env.agents})
        xs.append(env.uav_states)
    return np.array(xs)
