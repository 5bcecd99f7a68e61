"""The JSBSim aircraft file against the book's parameters, and its packaging."""

import math
import subprocess
import sys
import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest

from jsbsim_env import AEROSONDE, UAV
from jsbsim_env.simulation.jsbsim_backend import aircraft_root, available_aircraft

FT, SLUG = 0.3048, 14.59390293720636

# The trim table of docs/aircraft.md (both backends): Va -> (alpha deg, delta_e deg, delta_t).
TRIM_TABLE = {
    20: (9.876, -10.185, 0.2703),
    25: (4.717, -6.264, 0.3335),
    30: (1.901, -4.124, 0.3984),
    35: (0.200, -2.831, 0.4638),
    40: (-0.905, -1.992, 0.5296),
}

XML_TO_PARAM = {
    "CL0": "C_L_0",
    "CLalpha": "C_L_alpha",
    "CLq": "C_L_q",
    "CLde": "C_L_delta_e",
    "CDp": "C_D_p",
    "CDq": "C_D_q",
    "CDde": "C_D_delta_e",
    "CY0": "C_Y_0",
    "CYbeta": "C_Y_beta",
    "CYp": "C_Y_p",
    "CYr": "C_Y_r",
    "CYda": "C_Y_delta_a",
    "CYdr": "C_Y_delta_r",
    "Cl0": "C_ell_0",
    "Clbeta": "C_ell_beta",
    "Clp": "C_ell_p",
    "Clr": "C_ell_r",
    "Clda": "C_ell_delta_a",
    "Cldr": "C_ell_delta_r",
    "Cm0": "C_m_0",
    "Cmalpha": "C_m_alpha",
    "Cmq": "C_m_q",
    "Cmde": "C_m_delta_e",
    "Cn0": "C_n_0",
    "Cnbeta": "C_n_beta",
    "Cnp": "C_n_p",
    "Cnr": "C_n_r",
    "Cnda": "C_n_delta_a",
    "Cndr": "C_n_delta_r",
}


@pytest.fixture(scope="module")
def xml_root():
    return ET.parse(aircraft_root() / "aerosonde" / "aerosonde.xml").getroot()


def test_every_coefficient_of_the_book_is_in_the_xml_with_a_description(xml_root):
    functions = {f.get("name"): f for f in xml_root.iter("function")}
    for xml_name, param in XML_TO_PARAM.items():
        f = functions[f"aero/coefficient/{xml_name}"]
        assert f.find("description").text.strip(), xml_name
        assert float(f.find(".//value").text) == pytest.approx(getattr(AEROSONDE, param), abs=1e-12), xml_name
    physical = {
        "aero/rho-slug_ft3": AEROSONDE.rho * FT**3 / SLUG,
        "aero/M": AEROSONDE.M,
        "aero/alpha0-rad": AEROSONDE.alpha0,
        "aero/oswald-e": AEROSONDE.e,
        "propulsion/S-prop-ft2": AEROSONDE.S_prop / FT**2,
        "propulsion/C-prop": AEROSONDE.C_prop,
        "propulsion/k-motor-fps": AEROSONDE.k_motor / FT,
    }
    for name, value in physical.items():
        assert float(functions[name].find(".//value").text) == pytest.approx(value, rel=1e-12), name
        assert functions[name].find("description").text.strip()
    # the airframe-uncertainty factors multiply the book's values (jsbsim_env.simulation.airframe)
    scaled = {"CLalpha": "C_L_alpha", "CDp": "C_D_p", "Cmalpha": "C_m_alpha", "Cmq": "C_m_q"}
    for xml_name, param in scaled.items():
        assert functions[f"aero/coefficient/{xml_name}"].find("product/property").text == f"randomize/{param}"
    assert functions["propulsion/k-motor-fps"].find("product/property").text == "randomize/k_motor"


def test_metrics_and_mass_convert_exactly(xml_root):
    def num(path):
        return float(xml_root.find(path).text)

    assert num("metrics/wingarea") * FT**2 == pytest.approx(AEROSONDE.S, rel=1e-12)
    assert num("metrics/wingspan") * FT == pytest.approx(AEROSONDE.b, rel=1e-12)
    assert num("metrics/chord") * FT == pytest.approx(AEROSONDE.c, rel=1e-12)
    assert num("mass_balance/emptywt") * 0.45359237 == pytest.approx(AEROSONDE.mass, rel=1e-12)
    for tag, J in (("ixx", AEROSONDE.Jx), ("iyy", AEROSONDE.Jy), ("izz", AEROSONDE.Jz), ("ixz", AEROSONDE.Jxz)):
        assert num(f"mass_balance/{tag}") * SLUG * FT**2 == pytest.approx(J, rel=1e-12), tag


def test_flat_earth_gives_g_981_at_200_m(trim40):
    uav = UAV("jsbsim")
    uav.reset(trim40[1])
    assert uav.fdms[0]["accelerations/gravity-ft_sec2"] * FT == pytest.approx(9.81, rel=1e-9)


@pytest.mark.parametrize("backend", ["jsbsim", "ode"])
def test_trim_table(backend):
    from jsbsim_env import trim

    for V, (alpha, de, dt) in TRIM_TABLE.items():
        t = trim(V, backend=backend)
        assert math.degrees(t["alpha"]) == pytest.approx(alpha, abs=0.01), V
        assert math.degrees(t["elevator"]) == pytest.approx(de, abs=0.01), V
        assert t["throttle"] == pytest.approx(dt, abs=0.001), V


def test_jsbsim_forces_and_moments_equal_the_books_equations(rng):
    """Accelerations of the JSBSim file and the reference equations at random states and inputs."""
    n = 100
    lo = np.array([-100, -100, 150, 12, -5, -5, -1, -0.8, -3, -2, -2, -2])
    hi = np.array([100, 100, 250, 45, 5, 5, 1, 0.8, 3, 2, 2, 2])
    x = rng.uniform(lo, hi, (n, 12))
    u = rng.uniform([-1, -1, -1, 0], [1, 1, 1, 1], (n, 4))
    a_jsb = UAV("jsbsim", batch=n).accelerations(x, u)
    a_ode = UAV("ode", batch=n).accelerations(x, u)
    # Forces: g varies by 2h/R = 1.6e-6 over +-50 m on the 100-Earth-radius planet; moments are exact.
    np.testing.assert_allclose(a_jsb[:, :3], a_ode[:, :3], atol=5e-6)
    np.testing.assert_allclose(a_jsb[:, 3:], a_ode[:, 3:], rtol=1e-9, atol=1e-9)


def test_unknown_aircraft_lists_the_available_ones():
    with pytest.raises(ValueError, match="aerosonde"):
        UAV("jsbsim", aircraft="cessna999")
    with pytest.raises(ValueError, match="aerosonde"):
        UAV("ode", aircraft="cessna999")
    assert "aerosonde" in available_aircraft()


def test_aircraft_loads_from_an_installed_wheel(tmp_path, wheel):
    """A wheel unpacked outside the checkout finds its aircraft through importlib.resources."""
    site = tmp_path / "site"
    with zipfile.ZipFile(wheel[0]) as z:
        z.extractall(site)
    assert (site / "jsbsim_env" / "aircraft" / "aerosonde" / "Systems" / "attitude-autopilot.xml").is_file()
    code = (
        "import jsbsim_env, jsbsim_env.simulation.jsbsim_backend as b; from jsbsim_env import trim;"
        "print(b.aircraft_root()); print(round(trim(25.0, backend='jsbsim')['throttle'], 4))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code],
        cwd=tmp_path,
        env={"PYTHONPATH": str(site), "PATH": ""},
        capture_output=True,
        text=True,
        check=True,
    ).stdout.split()
    assert out[0].startswith(str(site)), out
    assert out[1] == "0.3335"
