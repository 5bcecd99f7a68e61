"""Conventions shared by the ``majppo`` command and the scripts in tools/: JSON output and errors.

``--json FILE`` writes the JSON to FILE; ``--json -`` writes it alone to stdout and sends the
human-readable report to stderr, so that ``... --json - | jq`` always gets valid JSON.

An error found after parsing is one line on stderr, ``error: --ARG VALUE: why``, and exit status 2,
like argparse's own errors; no traceback. The arguments that name files (``--config``, a YAML file,
``--run``/``--checkpoint``) are read here, or refused with such an error. Imports nothing heavy (the
tools use it too); what reading a checkpoint needs is imported when it is read.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import TextIO

STDOUT = "-"


class UsageError(Exception):
    """A command-line value that cannot be used; the message starts with the argument's name."""


def report_stream(json_dest: str | None) -> TextIO:
    """Where the human-readable report goes: stderr when the JSON takes stdout."""
    return sys.stderr if json_dest == STDOUT else sys.stdout


def check_json_dest(json_dest: str | None, arg: str = "--json") -> None:
    """Fail before the work, not after it, if the JSON cannot be written where asked."""
    if json_dest in (None, STDOUT):
        return
    path = Path(json_dest)
    if path.is_dir():
        raise UsageError(f"{arg} {json_dest}: is a directory")
    if not path.parent.is_dir():
        raise UsageError(f"{arg} {json_dest}: directory {path.parent} does not exist")


def write_json(data, json_dest: str) -> None:
    """Write ``data`` as indented JSON to the file ``json_dest``, or to stdout for ``-``."""
    text = json.dumps(data, indent=2) + "\n"
    if json_dest == STDOUT:
        sys.stdout.write(text)
        sys.stdout.flush()
    else:
        Path(json_dest).write_text(text)


def fail(message) -> int:
    """Print ``error: message`` on stderr; returns the exit status 2."""
    print(f"error: {message}", file=sys.stderr)
    return 2


def positive_int(text: str) -> int:
    """argparse type: an integer >= 1 (a count of episodes, workers, ...)."""
    return _int_at_least(text, 1)


def nonnegative_int(text: str) -> int:
    """argparse type: an integer >= 0 (a seed)."""
    return _int_at_least(text, 0)


def positive_float(text: str) -> float:
    """argparse type: a finite number > 0 (a distance, a duration)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not 0 < value < float("inf"):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text}")
    return value


def _int_at_least(text: str, low: int) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if value < low:
        raise argparse.ArgumentTypeError(f"must be >= {low}, got {value}")
    return value


def run_episode_arguments(ap: argparse.ArgumentParser, episodes: int) -> None:
    """--run, --episodes, --seed (the studies' validation range by default) and --json, for the tools
    that fly a trained run on episodes to look into it."""
    ap.add_argument("--run", required=True, help="a run directory (config.yaml, checkpoints/)")
    ap.add_argument("--episodes", type=positive_int, default=episodes)
    ap.add_argument("--seed", type=nonnegative_int, default=5000, help="first episode seed")
    ap.add_argument("--json", metavar="FILE|-", help="also write the table as JSON (- for stdout alone)")


# ----------------------------------------------------------------------------- what a file may run

TRUST_HELP = (
    "read the checkpoint with plain pickle, which runs any code it holds: only for a file from someone you "
    "trust (majppo's own checkpoints, older ones included, load without it)"
)


def trust_arguments(ap: argparse.ArgumentParser, checkpoint: bool = True) -> None:
    """--allow-factory (an env.factory of a run's or a config's file to import, majppo.factories) and
    --trust-checkpoint (majppo.checkpoint)."""
    ap.add_argument(
        "--allow-factory",
        action="append",
        default=[],
        metavar="MODULE:ATTR",
        help="let the config's env.factory be this one even if it is not the project's env nor a registered "
        "'jsbsim_env.envs' entry point (importing it runs its code)",
    )
    if checkpoint:
        ap.add_argument("--trust-checkpoint", action="store_true", help=TRUST_HELP)


def allow_factories(args) -> None:
    """The factories the user named on the command line: --allow-factory and --set env.factory=..."""
    import yaml

    from .factories import allow

    named = list(getattr(args, "allow_factory", None) or [])
    for kv in getattr(args, "set", None) or []:
        key, _, raw = kv.partition("=")
        if key.strip() == "env.factory":
            try:
                value = yaml.safe_load(raw)
            except yaml.YAMLError:
                continue  # the override's own parsing names the error
            if isinstance(value, str):
                named.append(value)
    allow(*named)


# ----------------------------------------------------------------------------- arguments naming files


def config_path(config: str) -> Path:
    """--config: a file, else the name of a shipped training configuration, else a UsageError."""
    from .resources import config_file, shipped_configs

    path = Path(config)
    if path.is_file():
        return path
    shipped = config_file(config)
    if shipped is None:
        raise UsageError(
            f"--config {config}: no such file, nor a shipped configuration ({', '.join(shipped_configs())})"
        )
    return shipped


def read_yaml(arg: str, path) -> dict:
    """The top-level mapping of a YAML file given as `arg`, or a UsageError naming it."""
    import yaml

    try:
        text = Path(path).read_text()
    except OSError as e:
        raise UsageError(f"{arg} {path}: {e.strerror or e}") from None
    try:
        data = yaml.safe_load(text) or {}
    except yaml.YAMLError as e:
        raise UsageError(f"{arg} {path}: not valid YAML: {' '.join(str(e).split())}") from None
    if not isinstance(data, dict):
        raise UsageError(f"{arg} {path}: expected a mapping at the top level, got {type(data).__name__}")
    return data
