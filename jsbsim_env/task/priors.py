"""The action priors a scenario may name (``action.prior``): a name and a factory.

With ``action.prior: NAME`` the task core builds ``factory(env, layout=..., **gains)`` once and a
copy per episode (``copy.deepcopy``: each keeps its own memory of its episode), and calls it as a
policy: ``prior(observations) -> {agent: command}`` on ``layout``'s observations, ``prior.reset()``
at each episode's start. The core knows the prior by its name alone, so the task does not import
the baselines: the package's ``__init__`` (the composition root) registers
``jsbsim_env.baselines.policies.ScriptedPolicy`` as ``scripted``. ``env`` is what the prior reads
of its env: ``scenario``, ``possible_agents`` and ``action_space(agent)``.
"""

from __future__ import annotations

from collections.abc import Callable

_FACTORIES: dict[str, Callable] = {}


def register_prior(name: str, factory: Callable) -> None:
    """Let scenarios name ``factory`` as their ``action.prior``."""
    _FACTORIES[name] = factory


def prior_factory(name: str) -> Callable:
    """The factory registered as ``name``; a LookupError naming the registered ones if none is."""
    try:
        return _FACTORIES[name]
    except KeyError:
        known = ", ".join(sorted(_FACTORIES)) or "none (import jsbsim_env registers 'scripted')"
        raise LookupError(f"action.prior: no prior registered as {name!r}; registered: {known}") from None
