"""Deterministic evaluation on a fixed seed set, for trained and scripted policies alike.

``evaluate(policy_fn, env_factory, seeds)`` plays one episode per seed (majppo.episode.play_episode)
with any callable mapping an observation dict to an action dict (if it has ``reset()``, that is
called at every episode start) and returns ``{metric: [value per episode]}``: ``return`` (summed over
agents), ``return_<agent>``, ``ep_len`` and every ``episode_metrics`` key. ``format_table`` prints
such rows as mean +- std.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch

from . import cli_io
from .checkpoint import latest_checkpoint, load_checkpoint
from .config import config_from_dict
from .episode import play_episode
from .policy import ActorBundle


def evaluate(policy_fn: Callable[[dict], dict], env_factory: Callable[[], object], seeds) -> dict[str, list[float]]:
    env = env_factory()
    rows: dict[str, list[float]] = {}
    try:
        for seed in seeds:
            ep = play_episode(env, policy_fn, seed)
            row = {
                "return": ep.total_return,
                **{f"return_{a}": v for a, v in ep.returns.items()},
                "ep_len": float(ep.length),
                **{k: float(v) for k, v in ep.metrics.items()},
            }
            for k, v in row.items():
                rows.setdefault(k, []).append(float(v))
    finally:
        env.close()
    return rows


def mean_metrics(run, policy: str, sets: list[str], seeds, env_run=None) -> dict[str, float]:
    """{metric: mean over the episodes} of a run's trained policy (policy "trained") or of a hand-written
    one (majppo.replay.POLICIES) in the env of ``env_run`` (default: the run's) changed by `sets`
    (``--set`` overrides)."""
    from .replay import replay_setup

    factory, _, make_policy = replay_setup(run=env_run or run, policy=policy, sets=sets)
    env = factory()
    pol = make_policy(env) if policy != "trained" or env_run in (None, run) else cli_io.trained_policy(run)
    env.close()
    return {k: float(np.mean(v)) for k, v in evaluate(pol, factory, seeds).items()}


def summarize(rows: dict[str, list[float]]) -> dict[str, dict[str, float]]:
    return {k: {"mean": float(np.mean(v)), "std": float(np.std(v)), "n": len(v)} for k, v in rows.items()}


def format_table(rows: dict[str, list[float]], title: str | None = None) -> str:
    """A plain-text table: metric | mean +- std | n (population std over episodes)."""
    stats = summarize(rows)
    w = max([len("metric")] + [len(k) for k in stats])

    def num(x: float) -> str:
        return f"{x:.4g}" if math.isfinite(x) else str(x)

    lines = [title] if title else []
    lines.append(f"{'metric':<{w}}  {'mean':>12}  {'std':>10}  {'n':>5}")
    lines.append("-" * (w + 33))
    for k, s in stats.items():
        lines.append(f"{k:<{w}}  {num(s['mean']):>12}  {num(s['std']):>10}  {s['n']:>5d}")
    return "\n".join(lines)


def write_json(rows: dict[str, list[float]], path: str | Path, **extra) -> None:
    """{"summary", "episodes", **extra} to the file ``path``, or to stdout for "-" (majppo.cli_io)."""
    cli_io.write_json({"summary": summarize(rows), "episodes": rows, **extra}, str(path))


class TrainedPolicy:
    """Mean-action (deterministic) policy from a checkpoint; keeps each agent's LSTM state."""

    def __init__(self, checkpoint: str | Path, trust: bool = False):
        ck = load_checkpoint(checkpoint, trust=trust)
        self.cfg = config_from_dict(ck["config"])
        self.spec = ck["env_spec"]
        self.bundle = ActorBundle(self.cfg, self.spec)
        self.bundle.actors.load_state_dict(ck["learner"]["actors"])
        for nm, s in zip(self.bundle.obs_norms, ck["learner"]["obs_norms"], strict=True):
            nm.load_state_dict(s)
        self.iteration = ck["iteration"]
        self.reset()

    @classmethod
    def from_run(cls, run_dir: str | Path, checkpoint: str | Path | None = None, trust: bool = False) -> TrainedPolicy:
        path = Path(checkpoint) if checkpoint else latest_checkpoint(run_dir)
        if path is None or not path.exists():
            raise FileNotFoundError(f"no checkpoint found in {run_dir}")
        return cls(path, trust=trust)

    def reset(self) -> None:
        self.hidden = self.bundle.initial_state(1)

    @torch.inference_mode()
    def __call__(self, obs: dict) -> dict:
        x = [np.asarray(obs[a], np.float32)[None] for a in self.spec.agents]
        means, self.hidden = self.bundle.step(x, self.hidden)
        return {
            a: np.clip(means[i][0], self.spec.act_low[i], self.spec.act_high[i]) for i, a in enumerate(self.spec.agents)
        }
