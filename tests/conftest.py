import numpy as np
import pytest

from jsbsim_env import trim
from jsbsim_env.trim import trim_state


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
