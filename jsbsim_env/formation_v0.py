"""The formation task in PettingZoo's module layout (as ``pettingzoo.butterfly.pistonball_v6``):
``parallel_env(**kw)``, ``env(**kw)`` (AEC, with PettingZoo's order and bounds checks), ``raw_env``
(AEC without them). The defaults suit the stock clients: ``infos="arrays"`` (numeric infos with the
same keys at every step), ``unit_actions=True`` (actions in [-1, 1]) and ``reward_scale=0.1`` (step
rewards of the order of 1); ``max_cycles``: the episode's steps (the scenario's ``episode_steps``).
Every other argument is ``FormationEnv``'s (scenario keys included)."""

from __future__ import annotations

from pettingzoo.utils import parallel_to_aec, wrappers

from .task.formation_env import FormationEnv

CLIENT_DEFAULTS = {"infos": "arrays", "unit_actions": True, "reward_scale": 0.1}


def parallel_env(max_cycles: int | None = None, **kwargs) -> FormationEnv:
    kwargs = {**CLIENT_DEFAULTS, **kwargs}
    if max_cycles is not None:
        kwargs["episode_steps"] = max_cycles
    return FormationEnv(**kwargs)


def raw_env(max_cycles: int | None = None, **kwargs):
    return parallel_to_aec(parallel_env(max_cycles, **kwargs))


def env(max_cycles: int | None = None, **kwargs):
    return wrappers.OrderEnforcingWrapper(wrappers.AssertOutOfBoundsWrapper(raw_env(max_cycles, **kwargs)))
