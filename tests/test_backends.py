"""The UAV interface: validation, clipping, divergence, determinism, reuse, batching."""

import math

import numpy as np
import pytest

from jsbsim_env import UAV, SimulationDiverged
from jsbsim_env.simulation.autopilot import AttitudeAutopilot, AutopilotGains

BACKENDS = ["jsbsim", "ode", "ode_numba"]  # ode_numba: the extra majppo[fast], which the tests install


@pytest.mark.parametrize("backend", BACKENDS)
def test_bad_input_names_what_is_wrong(backend, trim40):
    uav = UAV(backend)
    x0 = trim40[1]
    with pytest.raises(ValueError, match="state must have shape"):
        uav.reset(x0[:11])
    bad = x0.copy()
    bad[4] = np.nan
    with pytest.raises(ValueError, match="state must be finite"):
        uav.reset(bad)
    with pytest.raises(RuntimeError, match="reset"):
        uav.step_attitude([0.0, 0.0, 0.5])
    uav.reset(x0)
    with pytest.raises(ValueError, match=r"commands must have shape \(3,\)"):
        uav.step_attitude([0.0, 0.5])
    with pytest.raises(ValueError, match="commands must be finite"):
        uav.step_attitude([0.0, np.inf, 0.5])
    with pytest.raises(ValueError, match="surfaces must be finite"):
        uav.step_surfaces([0.0, 0.0, np.nan, 0.5])
    with pytest.raises(ValueError, match="whole number of frames"):
        uav.step_attitude([0.0, 0.0, 0.5], seconds=0.013)
    with pytest.raises(ValueError, match="unknown backend"):
        UAV("xplane")


@pytest.mark.parametrize("backend", BACKENDS)
def test_commands_beyond_limits_are_clipped(backend, trim40):
    uav = UAV(backend)
    uav.reset(trim40[1])
    uav.step_surfaces([5.0, -5.0, 5.0, 7.0], seconds=0.1)
    np.testing.assert_allclose(uav.surfaces, [1.0, -1.0, 1.0, 1.0])
    a, b = UAV(backend), UAV(backend)
    a.reset(trim40[1])
    b.reset(trim40[1])
    a.step_attitude([3.0, -3.0, 2.0], seconds=0.5)
    b.step_attitude([math.radians(45), -math.radians(50), 1.0], seconds=0.5)
    np.testing.assert_array_equal(a.state, b.state)


@pytest.mark.parametrize("backend", BACKENDS)
def test_divergence_raises_with_a_reason(backend, trim40):
    uav = UAV(backend)
    uav.reset(trim40[1])
    with pytest.raises(SimulationDiverged) as info:
        for _ in range(100):  # full nose-down elevator at full throttle: a vertical dive
            uav.step_surfaces([1.0, 0.0, 0.0, 1.0], seconds=0.1)
    assert "UAV 0" in info.value.reason and info.value.index.tolist() == [0]
    with pytest.raises(RuntimeError, match="reset"):  # a diverged model must be reset first
        uav.step_surfaces([0.0, 0.0, 0.0, 0.5])


@pytest.mark.parametrize("backend", BACKENDS)
def test_reused_model_flies_exactly_like_a_fresh_one(backend, trim40, rng):
    x0 = trim40[1].copy()
    x0[6] = 0.3
    cmds = rng.uniform([-0.5, -0.5, 0.0], [0.5, 0.5, 1.0], (20, 3))
    used = UAV(backend)
    used.reset(trim40[1])
    for c in cmds[::-1]:  # another episode first: integrators, inputs and history now hold state
        used.step_attitude(c)
    used.step_surfaces([0.1, 0.2, 0.0, 0.9])
    runs = []
    for uav in (used, UAV(backend)):
        uav.reset(x0)
        runs.append(np.array([uav.step_attitude(c) for c in cmds]))
    np.testing.assert_array_equal(runs[0], runs[1])  # bit for bit


def test_jsbsim_reuses_its_fdm_and_wraps_psi(trim40):
    uav = UAV("jsbsim")
    fdm = uav.fdms[0]
    x0 = trim40[1].copy()
    x0[8] = math.radians(179.0)
    uav.reset(x0)
    for _ in range(10):
        x = uav.step_attitude([0.0, 0.4, 0.53])  # right turn through psi = 180 deg
    assert uav.fdms[0] is fdm
    assert -math.pi < x[8] < 0.0  # wrapped from [0, 2 pi) to (-pi, pi]
    uav.reset(x0)
    assert uav.fdms[0] is fdm


@pytest.mark.parametrize("backend", BACKENDS)
def test_batch_equals_single_aircraft(backend, trim40, rng):
    x = np.tile(trim40[1], (3, 1))
    x[:, 1] = [0.0, 50.0, -50.0]
    x[:, 6] = [0.0, 0.2, -0.3]
    cmds = rng.uniform([-0.3, -0.4, 0.3], [0.3, 0.4, 0.8], (6, 3, 3))
    batch = UAV(backend, batch=3)
    batch.reset(x)
    xb = [batch.step_attitude(c) for c in cmds]
    for i in range(3):
        one = UAV(backend)
        one.reset(x[i])
        xi = [one.step_attitude(c[i]) for c in cmds]
        np.testing.assert_allclose(np.array(xb)[:, i], np.array(xi), rtol=0, atol=1e-9)


def test_python_autopilot_equals_the_jsbsim_channels(rng):
    """Surfaces and integrators of the two implementations for random states and commands."""
    lo = np.array([-100, -100, 150, 12, -5, -5, -2.5, -0.8, -3, -2, -2, -2])
    hi = np.array([100, 100, 250, 45, 5, 5, 2.5, 0.8, 3, 2, 2, 2])
    uav = UAV("jsbsim")
    fdm = uav.fdms[0]
    ap = AttitudeAutopilot(AutopilotGains(yaw_ki=0.05), 1)  # a yaw integrator too
    uav.set_gains(AutopilotGains(yaw_ki=0.05))
    for _ in range(100):
        x0, cmd = rng.uniform(lo, hi), rng.uniform([-0.78, -0.87, 0.0], [0.78, 0.87, 1.0])  # within the limits
        uav.reset(x0)
        uav.step_attitude(cmd, seconds=1 / 120)  # settles (dt = 0), then one frame on the new state
        ap.reset()
        ap(x0[None], cmd[None], 0.0)
        expected = ap(uav.state[None], cmd[None], 1 / 120)[0]
        np.testing.assert_allclose(uav.surfaces, expected, atol=1e-12)
        integrals = [fdm[f"ap/{a}/integral"] for a in ("roll", "pitch", "yaw")]
        np.testing.assert_allclose(integrals, ap.integral[0], atol=1e-15)


def test_gains_reach_jsbsim_and_bad_gains_are_refused():
    uav = UAV("jsbsim", gains={"pitch_kp": 0.1, "airspeed_trim": 30.0})
    assert uav.fdms[0]["ap/pitch/kp"] == pytest.approx(0.1)
    assert uav.fdms[0]["ap/airspeed-trim-fps"] * 0.3048 == pytest.approx(30.0)
    with pytest.raises(ValueError, match="unknown autopilot gain"):
        AutopilotGains.from_dict({"pitch_kpp": 0.1})
    with pytest.raises(ValueError, match="pitch_tc"):
        AutopilotGains.from_dict({"pitch_tc": 0.0})


def test_no_import_time_side_effects():
    """Importing the JSBSim backend leaves JSBSim's process-wide logger alone: a JSBSimUAV installs the
    quiet one when built (quiet=True, the default) or not at all (quiet=False); tools/bench.py's
    machine() describes the machine without pinning the process (main pins it, unless --no-pin)."""
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    code = f"""
import importlib.util, os, jsbsim
def name():
    return type(jsbsim.get_logger()).__name__
default = name()
import jsbsim_env, jsbsim_env.simulation.jsbsim_backend as b
print("after import", name() == default)
b.JSBSimUAV(quiet=False)
print("quiet=False", name() == default)
b.JSBSimUAV()
print("quiet=True", name() == "_Logger")
spec = importlib.util.spec_from_file_location("bench", {str(root / "tools/bench.py")!r})
bench = importlib.util.module_from_spec(spec)
spec.loader.exec_module(bench)
cores = os.sched_getaffinity(0)
m = bench.machine()
print("machine", os.sched_getaffinity(0) == cores and m["pinned_core"] is None)
"""
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    marks = ("after", "quiet=False", "quiet=True", "machine")  # JSBSim's banner may come in between
    lines = [ln for ln in r.stdout.splitlines() if ln.split(" ")[0] in marks]
    assert lines == ["after import True", "quiet=False True", "quiet=True True", "machine True"], r.stdout
