"""Wind and Dryden gusts (jsbsim_env.simulation.wind): the gust model's statistics, the same air on every
backend, ground track against airspeed, reproducible episodes, and calm air unchanged."""

import numpy as np
import pytest

from jsbsim_env import FormationEnv, UAVNavigationEnv, load_scenario
from jsbsim_env.geometry import body_to_ned, ned_to_body
from jsbsim_env.simulation import ode
from jsbsim_env.simulation.params import ODE_AIRCRAFT
from jsbsim_env.simulation.trim import trim
from jsbsim_env.simulation.uav import UAV
from jsbsim_env.simulation.wind import SIGMAS, DrydenGusts
from majppo_helpers import fly

MISSION = "configs/scenario/mission.yaml"
GUSTY = {"wind__steady": [0.0, 5.0, 0.0], "wind__gusts": "moderate"}


@pytest.mark.parametrize("altitude", ["low", "medium"])
def test_dryden_gusts_have_the_models_deviation_and_correlation(altitude):
    g = DrydenGusts("moderate", altitude, 40.0, 1 / 20)
    np.testing.assert_allclose(np.sqrt(np.diag(g.C @ g.stationary_cov @ g.C.T)), g.sigmas, rtol=1e-9)
    np.testing.assert_allclose(g.sigmas, [*SIGMAS[altitude]["moderate"][:1] * 2, SIGMAS[altitude]["moderate"][1]])
    seq = g.sample(np.random.default_rng(1), 50, 40000)  # 50 x 2,000 s
    np.testing.assert_allclose(seq.std(axis=(0, 1)), g.sigmas, rtol=0.04)
    if altitude == "low":  # u's correlation is exp(-V tau / L): e^-1 at tau = L / V = 5 s
        u = seq[:, :, 0]
        assert (u[:, :-100] * u[:, 100:]).mean() / (u**2).mean() == pytest.approx(np.exp(-1.0), abs=0.02)


def test_the_rotations_are_each_others_inverse():
    rng = np.random.default_rng(0)
    att, v = rng.uniform(-1, 1, (3, 5)), rng.normal(size=(5, 3))
    np.testing.assert_allclose(ned_to_body(*att, body_to_ned(*att, v)), v, atol=1e-12)


def _trim_start(backend):
    tr = trim(40.0, backend=backend, altitude=200.0)
    Va, a = tr["airspeed"], tr["alpha"]
    x0 = np.array([0, 0, 200, Va * np.cos(a), 0, Va * np.sin(a), 0, tr["theta"], 0, 0, 0, 0])
    return x0, np.array([tr["theta"], 0.0, tr["throttle"]])


@pytest.mark.parametrize("backend", ["jsbsim", "ode_numba"])
def test_a_steady_wind_moves_the_ground_track_but_not_the_trim_airspeed(backend):
    x0, cmd = _trim_start(backend)
    ends = {}
    for wind in ([0.0, 0.0, 0.0], [0.0, 10.0, 0.0], [-10.0, 0.0, 0.0]):
        uav = UAV(backend)
        uav.set_wind(wind)
        x = x0.copy()
        x[3:5] += wind[:2]  # drifting with the air mass (heading north, level: body = north-east)
        uav.reset(x)
        for _ in range(40):  # 20 s
            x = uav.step_attitude(cmd, 0.5)
        ends[tuple(wind)] = x[:3], float(uav.airspeed), float(np.linalg.norm(x[3:6]))
    calm = ends[(0.0, 0.0, 0.0)]
    (pn, pe, h), V, ground = ends[(0.0, 10.0, 0.0)]
    assert pe == pytest.approx(calm[0][1] + 200.0, abs=2.0) and pn == pytest.approx(calm[0][0], abs=2.0)
    assert V == pytest.approx(calm[1], abs=0.05) and ground == pytest.approx(np.hypot(calm[1], 10.0), abs=0.2)
    (pn, pe, h), V, ground = ends[(-10.0, 0.0, 0.0)]  # a headwind: 200 m less ground, the same airspeed
    assert pn == pytest.approx(calm[0][0] - 200.0, abs=2.0) and V == pytest.approx(calm[1], abs=0.05)
    assert ground == pytest.approx(calm[1] - 10.0, abs=0.2)


def test_both_backends_get_the_same_gusts_and_fly_alike_in_them():
    envs = {b: FormationEnv(MISSION, backend=b, **GUSTY) for b in ("jsbsim", "ode_numba")}
    for env in envs.values():
        env.reset(seed=5)
    seqs = [env.uav._gusts for env in envs.values()]
    assert seqs[0].shape == (3, 50 * 60, 3) and np.array_equal(seqs[0], seqs[1])  # bit for bit
    assert not np.array_equal(seqs[0][0], seqs[0][1])  # each UAV its own air
    x0, cmd = _trim_start("ode_numba")
    ends = []
    for backend in ("jsbsim", "ode_numba", "ode"):
        uav = UAV(backend)
        uav.reset(x0)
        uav.set_wind([0.0, 5.0, 0.0], seqs[0][0, :1200])
        for _ in range(20):  # 10 s in moderate gusts
            x = uav.step_attitude(cmd, 0.5)
        ends.append((x[:3], float(uav.airspeed)))
    np.testing.assert_allclose(ends[1][0], ends[2][0], atol=1e-6)  # the compiled model is the numpy one
    np.testing.assert_allclose(ends[0][0], ends[1][0], atol=2.0)  # JSBSim within 2 m after 10 s
    assert ends[0][1] == pytest.approx(ends[1][1], abs=0.2)
    with pytest.raises(RuntimeError, match="gust sequence of 1200 frames is used up"):
        uav.step_attitude(cmd, 0.5)


@pytest.mark.parametrize("backend", ["jsbsim", "ode_numba"])
def test_a_reused_env_in_wind_repeats_a_fresh_one_and_gusts_follow_the_seed(backend):
    def fly_in_gusts(env, seed):
        return fly(env, seed), env.uav._gusts.copy()

    used = FormationEnv(MISSION, backend=backend, **GUSTY)
    fly_in_gusts(used, 1)
    a, ga = fly_in_gusts(used, 2)
    b, gb = fly_in_gusts(FormationEnv(MISSION, backend=backend, **GUSTY), 2)
    assert np.array_equal(a, b) and np.array_equal(ga, gb)
    assert not np.array_equal(gb, fly_in_gusts(used, 3)[1])
    # the starts and obstacles are the calm episode's: the air is drawn after them
    calm = FormationEnv(MISSION, backend=backend)
    calm.reset(seed=2)
    used.reset(seed=2)
    assert np.array_equal(calm.task.start, used.task.start) and np.array_equal(calm.obstacles, used.obstacles)


def test_speed_terms_and_e_v_are_on_airspeed():
    env = FormationEnv(MISSION, backend="ode_numba", wind__steady=[-10.0, 0.0, 0.0])
    env.reset(seed=0)
    for _ in range(5):
        env.step({a: np.array([0.05, 0.0, 0.6], np.float32) for a in env.agents})
    ground = np.linalg.norm(env.uav_states[:, 3:6], axis=1)
    np.testing.assert_allclose(env.task.V[0], env.uav.airspeed)
    assert (np.abs(env.task.V[0] - ground) > 5.0).all()  # 10 m/s of headwind between them
    nav = UAVNavigationEnv(config="configs/scenario/single.yaml", backend="ode_numba", wind__steady=[-10.0, 0, 0])
    nav.reset(seed=0)
    nav.step(np.array([0.05, 0.0, 0.6], np.float32))
    assert nav._airspeed(nav._x) == pytest.approx(float(nav.uav.airspeed))
    assert nav._airspeed(nav._x) - np.linalg.norm(nav._x[3:6]) > 5.0


def test_zero_wind_is_calm_air_to_the_last_bit():
    rng = np.random.default_rng(3)
    x = np.array([[0, 0, 200, 38, 1, 2, 0.1, 0.05, 0.2, 0.1, -0.1, 0.05]] * 2) + rng.normal(0, 0.01, (2, 12))
    d = np.array([[-0.1, 0.02, 0.0, 0.6]] * 2)
    P = ODE_AIRCRAFT["aerosonde"]
    assert np.array_equal(ode.rk4(x, d, 1 / 120, P), ode.rk4(x, d, 1 / 120, P, np.zeros((2, 3))))
    assert load_scenario(MISSION).wind.calm and load_scenario(MISSION, wind__steady=[0, 0, 0]).wind.calm
    env = FormationEnv(MISSION, backend="ode")
    state = np.random.default_rng(9).bit_generator.state
    env.reset(seed=9)
    assert env.uav._air is None and env.uav._gusts is None
    fresh = np.random.default_rng(9)
    [fresh.uniform(*env.scenario.initial_box(i)) for i in range(3)]
    [fresh.uniform(*env.scenario.obstacle_box[k], size=6) for k in ("pn", "pe", "h")]
    assert fresh.bit_generator.state == env.np_random.bit_generator.state != state  # nothing drawn for the air


def test_bad_wind_is_named():
    for bad, message in (
        ({"wind__steady": [0, 40, 0]}, "wind.steady.east: 40 is outside"),
        ({"wind__steady": [0, 1]}, r"wind.steady: expected \[north, east, down\]"),
        ({"wind__gusts": "strong"}, "wind.gusts: 'strong' is not one of"),
        ({"wind__gust_altitude": "high"}, "wind.gust_altitude"),
        ({"wind__speed": 3}, "wind.speed: unknown key"),
    ):
        with pytest.raises(ValueError, match=message):
            load_scenario(MISSION, **bad)
    uav = UAV("ode")
    with pytest.raises(ValueError, match="gusts must be finite"):
        uav.set_wind(None, np.zeros((2, 10, 3)))
    with pytest.raises(ValueError, match="wind steady must have shape"):
        uav.set_wind([1.0, 2.0])


def test_cross_validation_in_a_crosswind_is_the_calm_one():
    """In a steady wind the motion relative to the air mass is the calm motion (the autopilots'
    scalers on the airspeed): every case's JSBSim-ODE difference is the calm case's."""
    from jsbsim_env.validation import crossval as cv

    calm = cv.open_loop_cases() + cv.closed_loop_cases(t_total=10.0)
    cases = cv.in_air(calm, "crosswind")
    assert cv.in_air(calm, "calm") is calm
    x = cases[0].x0
    assert np.linalg.norm(x[3:6]) > np.linalg.norm(calm[0].x0[3:6]) and np.array_equal(x[6:], calm[0].x0[6:])
    report = cv.summarise([cv.run_case(c) for c in cases], "crosswind")
    assert report["groups"]["open_loop"]["passed"] and report["groups"]["closed_loop"]["passed"], report["groups"]
    still = cv.summarise([cv.run_case(c) for c in calm], "calm")
    for kind in ("open_loop", "closed_loop"):
        for m in ("position_m", "angle_deg"):
            assert report["groups"][kind][m] == pytest.approx(still["groups"][kind][m], abs=1e-3), (kind, m)
    with pytest.raises(ValueError, match="unknown air 'storm'"):
        cv.in_air(calm, "storm")


def test_the_envelope_measures_airspeed_relative_to_the_air():
    x = np.array([0, 0, 200, 0.5, 0, 0, 0, 0, 0, 0, 0, 0.0])  # 0.5 m/s over the ground
    with pytest.raises(ValueError, match="airspeed 0.50 m/s below"):
        UAV("ode").reset(x)
    uav = UAV("ode")
    uav.set_wind([-30.0, 0.0, 0.0])  # into a 30 m/s headwind: 30.5 m/s of airspeed
    uav.reset(x)
    assert float(uav.airspeed) == pytest.approx(30.5) and np.array_equal(uav.air, [-30.0, 0.0, 0.0])
    assert UAV("ode").air is None


def test_the_autopilots_scaler_takes_the_airspeed_in_wind():
    """The scaler V_trim / max(V_a, V_min) on the airspeed, not |[u, v, w]|: JSBSim's ap/scaler after
    a step in a 10 m/s headwind, and the ODE autopilot at a windy state gives the surfaces of the
    calm autopilot at the velocity relative to the air."""
    from jsbsim_env.simulation.autopilot import AttitudeAutopilot, AutopilotGains

    x0, cmd = _trim_start("jsbsim")
    uav = UAV("jsbsim")
    uav.set_wind([-10.0, 0.0, 0.0])
    x = x0.copy()
    x[3] -= 10.0  # the trim airspeed, carried back by the headwind
    uav.reset(x)
    x = uav.step_attitude(cmd, 0.5)
    G = AutopilotGains()
    assert uav.fdms[0]["ap/scaler"] == pytest.approx(G.airspeed_trim / float(uav.airspeed), rel=1e-3)
    assert abs(uav.fdms[0]["ap/scaler"] - G.airspeed_trim / np.linalg.norm(x[3:6])) > 0.1
    rng = np.random.default_rng(3)
    xs = np.tile(x0, (4, 1))
    xs[:, 3:12] += rng.normal(0, [3, 1, 1, 0.1, 0.1, 0.5, 0.2, 0.2, 0.2], (4, 9))
    wind = rng.normal(0, 5, (4, 3))
    wind_body = ned_to_body(xs[:, 6], xs[:, 7], xs[:, 8], wind)
    relative = xs.copy()
    relative[:, 3:6] -= wind_body
    cmds = np.tile(cmd, (4, 1))
    windy = AttitudeAutopilot(G, 4)(xs, cmds, 1 / 120, wind_body)
    np.testing.assert_allclose(windy, AttitudeAutopilot(G, 4)(relative, cmds, 1 / 120), rtol=0, atol=1e-12)
    assert not np.allclose(windy, AttitudeAutopilot(G, 4)(xs, cmds, 1 / 120))
