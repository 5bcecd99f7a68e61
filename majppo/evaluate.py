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

from . import cli_io
from .episode import play_episode
from .trained_policy import TrainedPolicy  # re-exported: majppo.evaluate.TrainedPolicy (the README's example)

__all__ = ["TrainedPolicy", "evaluate", "format_table", "mean_metrics", "summarize", "write_json"]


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
    from .run import Run

    factory, _, make_policy = replay_setup(run=env_run or run, policy=policy, sets=sets)
    env = factory()
    pol = make_policy(env) if policy != "trained" or env_run in (None, run) else Run(run).policy()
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
