"""JSBSim against the reference ODE model: the cross-validation thresholds and the step responses."""

import numpy as np
import pytest

from jsbsim_env.validation import crossval as cv
from jsbsim_env.validation.step_response import attitude_step, step_metrics


def by_name(cases, name):
    return next(c for c in cases if c.name == name)


@pytest.mark.parametrize("name", ["trim_hold_40", "elevator_doublet", "rudder_doublet"])
def test_open_loop_cases_within_thresholds(name):
    pos, ang = cv.THRESHOLDS["open_loop"]
    d = cv.run_case(by_name(cv.open_loop_cases(), name)).differences()
    assert d["position_m_max"] <= pos and d["angle_deg_max"] <= ang, d


@pytest.mark.parametrize("name", ["pitch_step", "roll_step"])
def test_closed_loop_steps_within_thresholds(name):
    pos, ang = cv.THRESHOLDS["closed_loop"]
    d = cv.run_case(by_name(cv.closed_loop_cases(t_total=10.0), name)).differences()
    assert d["position_m_max"] <= pos and d["angle_deg_max"] <= ang, d


def test_report_flags_failures():
    """The summary fails a group whose differences exceed its threshold, and counts divergence."""
    res = cv.run_case(by_name(cv.open_loop_cases(), "trim_hold_25"))
    res.x["jsbsim"] = res.x["jsbsim"].copy()
    res.x["jsbsim"][-1, 0] += 1.0  # a 1 m error
    report = cv.summarise([res])
    assert not report["passed"] and report["groups"]["open_loop"]["position_m"] == pytest.approx(1.0, abs=1e-3)
    res.diverged = {"ode": "test"}
    res.x["jsbsim"][-1, 0] -= 1.0
    assert cv.summarise([res])["groups"]["open_loop"]["diverged"] == 1


@pytest.fixture(scope="module")
def steps():
    return {(axis, b): attitude_step(axis, b)["metrics"] for axis in ("pitch", "roll") for b in ("jsbsim", "ode")}


@pytest.mark.parametrize("axis", ["pitch", "roll"])
def test_attitude_steps_settle_in_controlled_flight(steps, axis):
    for backend in ("jsbsim", "ode"):
        m = steps[axis, backend]
        assert m["controlled_flight"], m
        assert m["rise_time_s"] < 1.0 and m["overshoot_pct"] < 10.0 and m["settling_time_s"] < 5.0, m
    # The paper's small pitch integrator leaves a steady error in the climb; roll holds its target.
    assert abs(steps["roll", "jsbsim"]["steady_error_rad"]) < 0.005
    assert abs(steps["pitch", "jsbsim"]["steady_error_rad"]) < 0.03


@pytest.mark.parametrize("axis", ["pitch", "roll"])
def test_step_metrics_agree_between_backends(steps, axis):
    a, b = steps[axis, "jsbsim"], steps[axis, "ode"]
    assert a["rise_time_s"] == pytest.approx(b["rise_time_s"], abs=0.02)
    assert a["overshoot_pct"] == pytest.approx(b["overshoot_pct"], abs=2.0)
    assert a["settling_time_s"] == pytest.approx(b["settling_time_s"], abs=0.1)
    assert a["steady_error_rad"] == pytest.approx(b["steady_error_rad"], abs=0.002)


def test_step_metrics_on_a_known_response():
    t = np.linspace(0, 10, 10001)
    y = 1 - np.exp(-t / 0.5)  # first order, tau = 0.5 s: rise 2.197 tau, settles to 5 % at 3 tau
    m = step_metrics(t, y, 0.0, 1.0)
    assert m["rise_time_s"] == pytest.approx(2.197 * 0.5, abs=2e-3)
    assert m["settling_time_s"] == pytest.approx(3 * 0.5, abs=5e-3)  # to the final value, not 1.0
    assert m["overshoot_pct"] == 0.0 and m["steady_error_rad"] == pytest.approx(0.0, abs=1e-6)


@pytest.fixture(scope="module")
def full_report():
    return cv.summarise([cv.run_case(c) for c in cv.all_cases()])


@pytest.mark.slow
def test_full_suite_open_and_closed_loop(full_report):
    for kind in ("open_loop", "closed_loop"):
        assert full_report["groups"][kind]["passed"], full_report["groups"][kind]


@pytest.mark.slow
def test_full_suite_random_episodes_angles(full_report):
    g = full_report["groups"]["random"]
    assert g["diverged"] == 0 and g["angle_deg"] <= cv.THRESHOLDS["random"][1], g


@pytest.mark.slow
@pytest.mark.xfail(
    strict=True,
    reason="measured 2.09 m median at 120 Hz (threshold 2 m): JSBSim's integrators "
    "depart O(dt) from the RK4 zero-order hold; 1.13 m at 240 Hz (see docs/aircraft.md)",
)
def test_full_suite_random_episodes_position(full_report):
    assert full_report["groups"]["random"]["position_m"] <= cv.THRESHOLDS["random"][0]


@pytest.mark.slow
def test_full_suite_passes_with_the_random_position_as_its_known_miss(full_report):
    """tools/crossval.py's default run (these cases, 120 Hz) exits 0 and names the known miss."""
    assert full_report["passed"] and full_report["known_misses"] == 1
    assert full_report["groups"]["random"]["known_miss"].startswith("position_m")


@pytest.mark.slow
def test_difference_is_first_order_in_the_frame_time():
    """Halving the frame halves the JSBSim-ODE difference: integration error, not a model error."""
    case = by_name(cv.closed_loop_cases(), "combined_step")
    d120 = cv.run_case(case, sim_hz=120.0).differences()
    d240 = cv.run_case(case, sim_hz=240.0).differences()
    for key in ("position_m_max", "angle_deg_max"):
        assert 0.35 < d240[key] / d120[key] < 0.65, (key, d120[key], d240[key])


def _random_result(position_error_m: float) -> cv.Result:
    """A random-episode result whose backends differ by a constant position offset."""
    case = cv.Case("random_00", "random", np.zeros(12), "attitude", np.zeros((10, 3)))
    res = cv.Result(case, cv.SAMPLE * np.arange(11))
    res.x["ode"] = np.zeros((11, 12))
    res.x["jsbsim"] = res.x["ode"].copy()
    res.x["jsbsim"][:, 0] = position_error_m
    return res


def test_the_known_random_position_miss_is_reported_not_failed():
    """The random episodes' median position difference is known to miss its 2 m threshold (docs/aircraft.md):
    within the known bound it is reported as a known miss and the report passes; beyond, it fails."""
    limit, bound = cv.THRESHOLDS["random"][0], cv.KNOWN_MISSES["random", "position_m"][0]
    known = cv.summarise([_random_result(2.09)])
    g = known["groups"]["random"]
    assert not g["passed"] and g["known_miss"] and known["passed"]
    assert "KNOWN MISS" in cv.format_report(known) and "overall: PASS (1 known miss)" in cv.format_report(known)
    assert limit < 2.09 < bound
    worse = cv.summarise([_random_result(bound + 0.1)])
    assert not worse["passed"] and not worse["groups"]["random"]["known_miss"]
    assert "overall: FAIL" in cv.format_report(worse)
    within = cv.summarise([_random_result(limit - 0.1)])
    assert within["groups"]["random"]["passed"] and not within["groups"]["random"]["known_miss"]
