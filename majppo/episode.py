"""One episode of a PettingZoo parallel env played by a policy: the one episode loop of ``majppo eval``,
``majppo replay``, tools/plots.py and the benchmarks.

A policy is any callable mapping the observation dict to an action dict; if it has ``reset()``, that
is called after every env reset, and if it has ``seed_episode(seed)``, that is called with the
episode's seed (a policy whose own draws follow the episode: ``RandomPolicy``). ``play_episode``
returns the per-agent returns, the length and the last step's infos (with its ``episode_metrics``);
an optional ``on_step`` callback sees the reset and every step, for callers that record more
(tools/plots.py's trajectories). The trainer's rollouts (``majppo.rollout.run_episodes``: many
envs in lockstep, batched inference, exploration noise) are a different loop.
No torch here: the tools import it without the trainer.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

StepCallback = Callable[[int, object, dict, dict, dict], None]


@dataclass
class EpisodeResult:
    seed: int
    returns: dict[str, float]  # summed reward of each agent, in the order of env.possible_agents
    length: int  # env steps
    infos: dict  # infos of the last step
    metrics: dict  # episode_metrics of the first agent whose last info has them, else {}

    @property
    def total_return(self) -> float:
        """The return summed over agents."""
        return sum(self.returns.values())

    @property
    def end(self) -> str:
        """Why the episode ended: the first agent's ``termination`` info, else "truncated"."""
        return next(iter(self.infos.values()), {}).get("termination") or "truncated"


def play_episode(env, policy: Callable[[dict], dict], seed: int, on_step: StepCallback | None = None) -> EpisodeResult:
    """Reset ``env`` with ``seed`` (then ``policy.reset()``, if it has one) and step it with ``policy``
    until any agent terminates or is truncated.

    ``on_step(t, env, obs, rewards, infos)`` is called after the reset (t = 0, rewards empty, the
    reset's infos) and after every step (t = 1 ... length)."""
    obs, infos = env.reset(seed=int(seed))
    agents = list(env.possible_agents)
    if hasattr(policy, "reset"):
        policy.reset()
    if hasattr(policy, "seed_episode"):
        policy.seed_episode(int(seed))
    if on_step is not None:
        on_step(0, env, obs, {}, infos)
    returns = {a: 0.0 for a in agents}
    steps = 0
    while True:
        obs, rewards, terms, truncs, infos = env.step(policy(obs))
        steps += 1
        for a in agents:
            returns[a] += float(rewards.get(a, 0.0))
        if on_step is not None:
            on_step(steps, env, obs, rewards, infos)
        if any(terms.get(a, False) or truncs.get(a, False) for a in agents):
            break
    metrics = next((infos[a]["episode_metrics"] for a in agents if "episode_metrics" in infos.get(a, {})), {})
    return EpisodeResult(int(seed), returns, steps, infos, metrics)


class RandomPolicy:
    """Uniform samples of each agent's action space, for any env. An episode's draws follow from the
    policy's ``seed`` and the episode's seed alone (``seed_episode``, which ``play_episode`` calls),
    so that every command flies the same episode for the same seed (``tools/fly.py``, ``majppo
    eval|replay``, tools/plots.py), whichever episodes it flew before."""

    def __init__(self, env, seed: int = 0):
        self.spaces = {a: env.action_space(a) for a in env.possible_agents}
        self.seed = int(seed)
        self.seed_episode(0)

    def seed_episode(self, episode_seed: int) -> None:
        for k, sp in enumerate(self.spaces.values()):
            sp.seed(int(np.random.SeedSequence([self.seed, int(episode_seed), k]).generate_state(1)[0]))

    def __call__(self, obs: dict) -> dict:
        return {a: sp.sample() for a, sp in self.spaces.items()}
