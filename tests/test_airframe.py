"""Airframe uncertainty (jsbsim_env.simulation.airframe, a scenario's randomize: section): every factor acts on
JSBSim as on the reference equations, episodes follow the seed, and bad values are named."""

import numpy as np
import pytest

from jsbsim_env import FormationEnv, UAVNavigationEnv, load_scenario
from jsbsim_env.simulation.airframe import INERTIA, SCALED, scaled_params
from jsbsim_env.simulation.params import AEROSONDE
from jsbsim_env.simulation.uav import UAV
from jsbsim_env.task.scenario import ScenarioError
from majppo_helpers import fly

MISSION = "configs/scenario/mission.yaml"
RANDOM = {f"randomize__{k}": 0.2 for k in SCALED}


@pytest.mark.parametrize("name", SCALED)
def test_each_factor_moves_jsbsim_as_the_books_equations(rng, name):
    """Accelerations at random states and inputs with one parameter scaled, a factor per aircraft:
    JSBSim (point mass, randomize/* properties) equals the ODE model (scaled AircraftParams) to the
    tolerances of the book's airframe (tests/test_aircraft.py), and both differ from the book's."""
    n = 50
    lo = np.array([-100, -100, 150, 12, -5, -5, -1, -0.8, -3, -2, -2, -2])
    hi = np.array([100, 100, 250, 45, 5, 5, 1, 0.8, 3, 2, 2, 2])
    x = rng.uniform(lo, hi, (n, 12))
    u = rng.uniform([-1, -1, -1, 0], [1, 1, 1, 1], (n, 4))
    scales = np.ones((n, len(SCALED)))
    scales[:, SCALED.index(name)] = rng.uniform(0.7, 1.3, n)
    a = {}
    for backend in ("jsbsim", "ode"):
        uav = UAV(backend, batch=n)
        book = uav.accelerations(x, u)
        uav.set_airframe(scales)
        a[backend] = uav.accelerations(x, u)
        assert np.abs(a[backend] - book).max() > 1e-2, backend  # the factor acts
    np.testing.assert_allclose(a["jsbsim"][:, :3], a["ode"][:, :3], atol=5e-6)
    np.testing.assert_allclose(a["jsbsim"][:, 3:], a["ode"][:, 3:], rtol=1e-9, atol=1e-9)


def test_scaled_params_are_the_books_times_the_factors():
    s = np.array([1.1, 0.8, 1.2, 0.9, 1.05, 0.95, 1.3])
    P = scaled_params(AEROSONDE, s)
    assert P.mass == AEROSONDE.mass * 1.1 and P.k_motor == AEROSONDE.k_motor * 1.3
    assert all(getattr(P, k) == getattr(AEROSONDE, k) * 0.8 for k in INERTIA)
    assert (P.C_L_alpha, P.C_D_p, P.C_m_alpha, P.C_m_q) == tuple(
        getattr(AEROSONDE, k) * f for k, f in zip(("C_L_alpha", "C_D_p", "C_m_alpha", "C_m_q"), s[2:6], strict=True)
    )
    assert P.C_L_0 == AEROSONDE.C_L_0 and P.S == AEROSONDE.S
    batch = scaled_params(AEROSONDE, np.stack([s, np.ones(7)]))
    np.testing.assert_array_equal(batch.mass, [AEROSONDE.mass * 1.1, AEROSONDE.mass])


def test_the_compiled_model_flies_each_aircraft_on_its_own_airframe(rng):
    """Three aircraft, three airframes, 10 s through the autopilot: the compiled model is the numpy
    one, JSBSim within 0.05 m; the book's airframe again after set_airframe(None)."""
    x0 = np.tile([0.0, 0.0, 200.0, 40.0, 0.0, 1.5, 0.0, 0.04, 0.0, 0.0, 0.0, 0.0], (3, 1))
    scales = rng.uniform(0.8, 1.2, (3, len(SCALED)))
    cmd = np.tile([0.05, 0.2, 0.6], (3, 1))
    ends = {}
    for backend in ("jsbsim", "ode_numba", "ode"):
        uav = UAV(backend, batch=3)
        uav.set_airframe(scales)
        uav.reset(x0)
        for _ in range(20):
            x = uav.step_attitude(cmd, 0.5)
        uav.set_airframe(None)
        uav.reset(x0)
        ends[backend] = x, uav.step_attitude(cmd, 0.5)
    np.testing.assert_allclose(ends["ode_numba"][0], ends["ode"][0], atol=1e-9)
    np.testing.assert_allclose(ends["jsbsim"][0][:, :3], ends["ode"][0][:, :3], atol=0.05)
    assert np.ptp(ends["ode"][0][:, 0]) > 1.0  # three airframes, three tracks
    for backend in ("jsbsim", "ode_numba"):
        book = UAV(backend, batch=3)
        book.reset(x0)
        assert np.array_equal(ends[backend][1], book.step_attitude(cmd, 0.5))


@pytest.mark.parametrize("backend", ["jsbsim", "ode_numba"])
def test_randomized_episodes_follow_the_seed_and_keep_the_rest_of_the_episode(backend):
    gusty = {"wind__gusts": "light"}
    used = FormationEnv(MISSION, backend=backend, **gusty, **RANDOM)
    fly(used, 1)
    first = used.airframe.copy()
    a = fly(used, 2)
    fresh = FormationEnv(MISSION, backend=backend, **gusty, **RANDOM)
    b = fly(fresh, 2)
    assert np.array_equal(a, b) and np.array_equal(used.airframe, fresh.airframe)
    assert used.airframe.shape == (3, len(SCALED)) and not np.array_equal(first, used.airframe)
    assert np.all(np.abs(used.airframe - 1.0) <= 0.2) and np.ptp(used.airframe, axis=0).min() > 0
    # the starts, the obstacles and the gusts are those of the same episode without it: drawn last
    plain = FormationEnv(MISSION, backend=backend, **gusty)
    plain.reset(seed=2)
    used.reset(seed=2)
    assert plain.airframe is None
    assert np.array_equal(plain.task.start, used.task.start) and np.array_equal(plain.obstacles, used.obstacles)
    assert np.array_equal(plain.uav._gusts, used.uav._gusts)
    assert not np.array_equal(fly(plain, 2), a)


def test_the_single_uav_env_randomizes_its_aircraft():
    env = UAVNavigationEnv(config="configs/scenario/single.yaml", backend="ode_numba", randomize__mass=0.3)
    env.reset(seed=4)
    assert env.airframe.shape == (1, len(SCALED)) and 0.7 <= env.airframe[0, 0] <= 1.3
    np.testing.assert_array_equal(env.airframe[0, 1:], 1.0)
    np.testing.assert_array_equal(env.uav._scales, env.airframe)


def test_bad_randomization_is_named():
    with pytest.raises(ScenarioError, match=r"randomize.mass: 0.7 is outside the allowed range \[0.0, 0.5\]"):
        load_scenario(MISSION, randomize__mass=0.7)
    with pytest.raises(ScenarioError, match="randomize.wingspan: unknown key"):
        load_scenario(MISSION, randomize__wingspan=0.1)
    with pytest.raises(ScenarioError, match="randomize.C_D_p: expected a finite number"):
        load_scenario(MISSION, randomize__C_D_p="much")
    uav = UAV("ode")
    with pytest.raises(ValueError, match=r"airframe scales must have shape \(7,\)"):
        uav.set_airframe([1.0, 1.0])
    with pytest.raises(ValueError, match="airframe scales must be positive"):
        uav.set_airframe([1.0, 0.0, 1.0, 1.0, 1.0, 1.0, 1.0])
