"""A run directory as one object, ``Run(dir)``: its configuration, its env factory, its checkpoints
and its trained policy, read the one way majppo eval, majppo replay, the study, tools/ and
experiments/ read them.

A value that cannot be used is a cli_io.UsageError whose message starts with the argument that
named it (``--run`` unless told, ``--checkpoint`` for a checkpoint file): the commands print it in
one line and exit 2. A checkpoint is read without running code from it unless `trust`
(majppo.checkpoint); an env factory goes through the rules of majppo.factories.
"""

from __future__ import annotations

import functools
from pathlib import Path

from . import cli_io


class Run:
    """The run directory `path`, named on the command line by `arg`."""

    def __init__(self, path: str | Path, arg: str = "--run"):
        self.path = Path(path)
        self.arg = arg
        self.name = str(path)  # as given, for the messages

    def __repr__(self) -> str:
        return f"Run({str(self.path)!r})"

    def _error(self, what: str) -> cli_io.UsageError:
        return cli_io.UsageError(f"{self.arg} {self.name}: {what}")

    def config_dict(self) -> dict:
        """The run's config.yaml as written (a mapping), for overrides to be applied to."""
        src = self.path / "config.yaml"
        if not src.exists():
            raise self._error(f"{src} does not exist")
        return cli_io.read_yaml(self.arg, src)

    @functools.cached_property
    def config(self):
        """The run's Config (its config.yaml; the resolved scenario the trainer wrote in it)."""
        from .config import config_from_dict

        return config_from_dict(self.config_dict())

    def env_factory(self, sets=(), backend: str | None = None, config=None):
        """The EnvFactory of the run's env (of `config`, e.g. a checkpoint's, if given) changed by
        the ``--set`` overrides `sets` and `backend`. A ConfigError names a bad key; a factory
        nobody allowed (majppo.factories) is a UsageError naming the run."""
        from .config import apply_overrides, config_from_dict
        from .rollout import EnvFactory

        cfg = config if config is not None else self.config
        if sets:
            cfg = config_from_dict(apply_overrides(cfg.to_dict(), list(sets)))
        try:
            return EnvFactory.from_config(cfg.env, backend=backend)
        except ImportError as e:  # FactoryNotAllowed: the run's config names a factory nobody allowed
            raise self._error(str(e)) from None

    def latest_checkpoint(self) -> Path | None:
        """The run's last checkpoint (checkpoints/last.pt, else the newest), None before the first."""
        from .checkpoint import latest_checkpoint

        return latest_checkpoint(self.path)

    def checkpoint(self, checkpoint: str | Path | None = None) -> Path:
        """The checkpoint file `checkpoint` (``--checkpoint``), else the run's latest; a UsageError
        naming the argument if there is none."""
        from .checkpoint import checkpoint_dir

        if checkpoint:
            path = Path(checkpoint)
            if not path.is_file():
                raise cli_io.UsageError(f"--checkpoint {checkpoint}: no such file")
            return path
        if not self.path.is_dir():
            raise self._error("no such run directory")
        path = self.latest_checkpoint()
        if path is None:
            raise self._error(f"no checkpoint in {checkpoint_dir(self.path)}")
        return path

    def iteration(self) -> int | None:
        """The iteration the run's latest checkpoint ends (None before the first)."""
        from .checkpoint import load_checkpoint

        path = self.latest_checkpoint()
        return None if path is None else load_checkpoint(path)["iteration"]

    def load_checkpoint(self, checkpoint: str | Path | None = None, trust: bool = False) -> dict:
        """The contents of ``checkpoint(checkpoint)``, or a UsageError naming the argument."""
        from .checkpoint import load_checkpoint

        return self._reading(checkpoint, lambda path: load_checkpoint(path, trust=trust))

    def policy(self, checkpoint: str | Path | None = None, trust: bool = False):
        """The TrainedPolicy (mean actions) of ``checkpoint(checkpoint)``, or a UsageError naming the
        argument that is wrong."""
        from .trained_policy import TrainedPolicy

        return self._reading(checkpoint, lambda path: TrainedPolicy(path, trust=trust))

    def _reading(self, checkpoint, read):
        from .checkpoint import CheckpointError

        arg = "--checkpoint" if checkpoint else self.arg
        path = self.checkpoint(checkpoint)
        try:
            return read(path)
        except CheckpointError as e:  # refused, unreadable, not ours: it names the file
            raise cli_io.UsageError(f"{arg} {e}") from None
        except Exception as e:  # torch.load and load_state_dict fail in many ways on a file that is not ours
            raise cli_io.UsageError(
                f"{arg} {path}: not a readable checkpoint ({type(e).__name__}: {' '.join(str(e).split())[:200]})"
            ) from None
