"""A trained policy read from a checkpoint (majppo eval, replay, tools). Its own module below
majppo.cli_io (which reads --run/--checkpoint into one) and majppo.evaluate, so neither of those
imports the other."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from .checkpoint import load_checkpoint
from .config import config_from_dict
from .policy import ActorBundle


class TrainedPolicy:
    """Mean-action (deterministic) policy from a checkpoint; keeps each agent's LSTM state."""

    def __init__(self, checkpoint: str | Path, trust: bool = False):
        ck = load_checkpoint(checkpoint, trust=trust)  # trust: plain pickle (majppo.checkpoint)
        self.cfg = config_from_dict(ck["config"])
        self.spec = ck["env_spec"]
        self.bundle = ActorBundle(self.cfg, self.spec)
        self.bundle.actors.load_state_dict(ck["learner"]["actors"])
        for nm, s in zip(self.bundle.obs_norms, ck["learner"]["obs_norms"], strict=True):
            nm.load_state_dict(s)
        self.iteration = ck["iteration"]
        self.reset()

    def reset(self) -> None:
        self.hidden = self.bundle.initial_state(1)

    @torch.inference_mode()
    def __call__(self, obs: dict) -> dict:
        x = [np.asarray(obs[a], np.float32)[None] for a in self.spec.agents]
        means, self.hidden = self.bundle.step(x, self.hidden)
        return {
            a: np.clip(means[i][0], self.spec.act_low[i], self.spec.act_high[i]) for i, a in enumerate(self.spec.agents)
        }
