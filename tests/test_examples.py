"""The examples (examples/*.py) run as a user runs them, shortened, with the real client libraries
(the `clients` extra; without it, skipped): each exits 0 and prints its learning figure."""

from __future__ import annotations

import importlib.util
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
NUMBER = r"(-?\d+\.\d+)"

# script, its arguments in CI, the modules it needs, slow
EXAMPLES = {
    "torchrl_formation.py": (["--iters", "4", "--episodes", "1"], ["torchrl"], False),
    "sb3_single_uav.py": (["--steps", "4096", "--episodes", "5"], ["stable_baselines3"], True),
    "sb3_formation_supersuit.py": (["--steps", "3072", "--episodes", "2"], ["stable_baselines3", "supersuit"], True),
    "benchmarl_formation.py": (["--frames", "2000", "--batch", "500"], ["benchmarl"], True),
    "rllib_formation.py": (["--iters", "3", "--batch", "600"], ["ray.rllib"], True),
}


def _missing(modules):
    for m in modules:
        try:
            if importlib.util.find_spec(m) is None:
                return m
        except ImportError:  # the parent package is there, a dependency of the module is not
            return m
    return None


@pytest.mark.parametrize(
    "script",
    [pytest.param(s, marks=[pytest.mark.slow] if slow else []) for s, (_, _, slow) in EXAMPLES.items()],
)
def test_the_example_runs_and_prints_its_learning_figure(script):
    args, modules, _ = EXAMPLES[script]
    missing = _missing(modules)
    if missing:
        pytest.skip(f"{missing} is not installed (the `clients` extra)")
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    r = subprocess.run(
        [sys.executable, str(ROOT / "examples" / script), *args], capture_output=True, text=True, env=env, cwd=ROOT
    )
    assert r.returncode == 0, r.stderr[-3000:]
    last = r.stdout.strip().splitlines()[-1]
    figures = re.findall(rf"{NUMBER}\D+{NUMBER}", last.split(":")[-1])
    assert figures, f"no 'before -> after' figure in {last!r}"
