"""The compiled reference model (backend "ode_numba") against the numpy one it repeats: the same
equations and autopilot, so the same flight to round-off (the interface's contract, divergence
included, is tests/test_backends.py's, run on every backend)."""

import numpy as np
import pytest

from jsbsim_env import UAV, FormationEnv, trim
from jsbsim_env.baselines.policies import ScriptedPolicy
from jsbsim_env.simulation.trim import trim_state

pytest.importorskip("numba")


@pytest.fixture(scope="module")
def trimmed():
    tr = trim(40.0, backend="ode")
    return tr, trim_state(40.0, tr["alpha"])


def pair(n, x):
    a, b = UAV("ode", batch=n), UAV("ode_numba", batch=n)
    a.reset(x)
    b.reset(x)
    return a, b


def test_attitude_and_surface_steps_agree_to_round_off(trimmed):
    tr, x0 = trimmed
    rng = np.random.default_rng(1)
    x = np.tile(x0, (3, 1))
    x[:, 6:9] += rng.uniform(-0.4, 0.4, (3, 3))  # attitudes apart: every channel works
    x[:, 9:12] += rng.uniform(-0.3, 0.3, (3, 3))
    a, b = pair(3, x)
    for k in range(30):  # 15 s of manoeuvres, commands saturating the rate limits now and then
        theta = tr["theta"] + rng.uniform(-0.4, 0.4, 3)
        cmd = np.column_stack([theta, rng.uniform(-0.5, 0.5, 3), rng.uniform(0, 1, 3)])
        xa, xb = a.step_attitude(cmd), b.step_attitude(cmd)
        assert np.allclose(xa, xb, rtol=1e-9, atol=1e-9), k
    assert np.allclose(a.surfaces, b.surfaces, atol=1e-9)
    assert np.allclose(a.autopilot.integral, b.autopilot.integral, atol=1e-12)
    for _ in range(10):
        u = np.column_stack([rng.uniform(-0.2, 0.2, (3, 3)), rng.uniform(0, 1, 3)])
        assert np.allclose(a.step_surfaces(u, seconds=0.1), b.step_surfaces(u, seconds=0.1), rtol=1e-9, atol=1e-9)
    assert np.array_equal(a.surfaces, b.surfaces)


def test_a_formation_episode_flies_the_same_on_both(trimmed):
    envs = [FormationEnv(backend=b) for b in ("ode", "ode_numba")]
    tracks = []
    for env in envs:
        policy = ScriptedPolicy(env)
        obs, _ = env.reset(seed=7)
        xs = [env.uav_states]
        while env.agents:
            obs, *_ = env.step(policy(obs))
            xs.append(env.uav_states)
        tracks.append(np.array(xs))
    assert tracks[0].shape == tracks[1].shape
    assert np.abs(tracks[0] - tracks[1]).max() < 1e-6


def test_unknown_backend_names_the_compiled_one():
    with pytest.raises(ValueError, match="'ode_numba'"):
        UAV("odd")
