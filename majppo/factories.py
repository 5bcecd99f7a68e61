"""Which ``env.factory`` strings may be imported: a run's config.yaml comes from whoever wrote the run.

``env.factory = "module:attribute"`` is imported and called by the trainer, ``majppo eval`` and
``majppo replay``. Importing a module runs its code, so a factory named by a file is used only if it is

- one of the project's own envs (``PROJECT_ENVS``; a module of jsbsim_env or majppo is imported to
  look, and the attribute must be one of those envs, under whatever name it is reached);
- an entry point of the group ``jsbsim_env.envs`` that an installed package registers (its value,
  ``module:attribute``), e.g. in a package's pyproject.toml::

      [project.entry-points."jsbsim_env.envs"]
      my_env = "my_package.envs:MyEnv"

- or allowed by the user: ``allow(path)``, which the commands call for ``--allow-factory PATH`` and
  for an ``env.factory`` given on their command line (``--set env.factory=PATH``).

Anything else is refused with ``FactoryNotAllowed`` (an ImportError) before it is imported.
"""

from __future__ import annotations

import importlib

ENTRY_POINT_GROUP = "jsbsim_env.envs"
PROJECT_PACKAGES = ("jsbsim_env", "majppo")
# the project's env factories, by their shortest import path (any alias of the same object is accepted)
PROJECT_ENVS = ("jsbsim_env:FormationEnv", "jsbsim_env:single_uav", "majppo.toy:ToyFormationEnv", "majppo.toy:make_toy")

_allowed: set[str] = set()  # allowed by the user in this process


class FactoryNotAllowed(ImportError):
    """An env.factory that is not the project's, not registered and not allowed by the user."""


def allow(*paths: str) -> None:
    """Let this process import and call these factories (the user's say: a command-line argument)."""
    _allowed.update(p.strip() for p in paths)


def entry_point_factories() -> set[str]:
    """The ``module:attribute`` values of the installed packages' ``jsbsim_env.envs`` entry points."""
    from importlib.metadata import entry_points

    return {ep.value.replace(" ", "") for ep in entry_points(group=ENTRY_POINT_GROUP)}


def resolve(path: str):
    """The object ``module:attribute`` names (imported; an ImportError names what is missing)."""
    module, _, name = path.partition(":")
    try:
        obj = importlib.import_module(module)
    except ImportError as e:
        raise ImportError(f"env.factory {path!r}: cannot import module {module!r}: {e}") from e
    for part in name.split("."):
        try:
            obj = getattr(obj, part)
        except AttributeError:
            raise ImportError(f"env.factory {path!r}: module {module!r} has no attribute {name!r}") from None
    return obj


def _project_envs() -> list:
    return [resolve(p) for p in PROJECT_ENVS]


def check(path: str) -> None:
    """Return if `path` may be imported and called as an env factory, else raise FactoryNotAllowed
    (or the ImportError of a project module that lacks the attribute)."""
    path = path.strip()
    if path in _allowed or path in PROJECT_ENVS or path in entry_point_factories():
        return
    module = path.partition(":")[0]
    if module.split(".")[0] in PROJECT_PACKAGES:  # the project's own code: importing it to look is safe
        obj = resolve(path)
        if any(obj is env for env in _project_envs()):
            return
        why = "is not one of the project's envs"
    else:
        why = "is not one of the project's envs, nor a registered entry point"
    raise FactoryNotAllowed(
        f"env.factory {path!r} {why} ({', '.join(PROJECT_ENVS)}; entry points: group {ENTRY_POINT_GROUP!r}); "
        f"importing it runs its code: pass --allow-factory {path} if you trust it"
    )
