import numpy as np
import pytest

from jsbsim_env import trim
from jsbsim_env.simulation.trim import trim_state


@pytest.fixture(scope="session")
def trim40():
    tr = trim(40.0, backend="ode")
    return tr, trim_state(40.0, tr["alpha"])


@pytest.fixture(scope="session")
def trim25():
    tr = trim(25.0, backend="ode")
    return tr, trim_state(25.0, tr["alpha"])


@pytest.fixture
def rng():
    return np.random.default_rng(12345)


@pytest.fixture(scope="session")
def wheel(tmp_path_factory):
    """(path of a wheel built from the repository, the build's output). Built from a copy of the
    checkout, so that no build/ or *.egg-info is left in it and stale build/ files cannot leak in."""
    import shutil
    import subprocess
    import sys
    from pathlib import Path

    repo = Path(__file__).resolve().parent.parent
    tmp = tmp_path_factory.mktemp("wheel")
    src = tmp / "src"
    shutil.copytree(
        repo,
        src,
        ignore=shutil.ignore_patterns(
            ".git", ".venv", "build", "dist", "runs", "*.egg-info", "__pycache__", ".pytest_cache", "*.rrd"
        ),
    )
    r = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-w", str(tmp / "dist"), str(src)],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stdout + r.stderr
    return next((tmp / "dist").glob("majppo-*.whl")), r.stdout + r.stderr
