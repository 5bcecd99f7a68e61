"""JSBSim behind the UAV interface: one reused FGFDMExec per UAV, stepped frame by frame.

Timing: JSBSim integrates, in each frame, the derivatives computed at the end of the previous one.
So that an input written before a step acts from that step's first frame, as in the ODE model's
zero-order hold, each step first re-evaluates the derivatives at the current state with the new
inputs and integration suspended (one frame of cost per step), and the first step after a reset
re-seeds the multistep integrator's history with them (run_ic).
"""

from __future__ import annotations

import math

import jsbsim
import numpy as np

from ..resources import aircraft_root
from .airframe import SCALED
from .backend import UAVBackend

FT = 0.3048

# Propagate-owned state properties, in the interface's order (converted to SI on read).
_STATE_PROPS = (
    "position/lat-gc-rad",
    "position/long-gc-rad",
    "position/h-sl-ft",
    "velocities/u-fps",
    "velocities/v-fps",
    "velocities/w-fps",
    "attitude/phi-rad",
    "attitude/theta-rad",
    "attitude/psi-rad",
    "velocities/p-rad_sec",
    "velocities/q-rad_sec",
    "velocities/r-rad_sec",
)
_IC_PROPS = (
    "ic/lat-gc-rad",
    "ic/long-gc-rad",
    "ic/h-sl-ft",
    "ic/u-fps",
    "ic/v-fps",
    "ic/w-fps",
    "ic/phi-rad",
    "ic/theta-rad",
    "ic/psi-true-rad",
    "ic/p-rad_sec",
    "ic/q-rad_sec",
    "ic/r-rad_sec",
)
_CANONICAL_STATE = np.array([0.0, 0.0, 200.0, 30.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
_CANONICAL_PASSES = 4
_SURFACE_PROPS = ("fcs/delta-e-rad", "fcs/delta-a-rad", "fcs/delta-r-rad", "fcs/delta-t-norm")
_COMMAND_PROPS = ("ap/theta-cmd-rad", "ap/phi-cmd-rad", "ap/throttle-cmd-norm")
# The airframe factors (jsbsim_env.simulation.airframe.SCALED), but the mass: properties of the aircraft file.
_SCALE_PROPS = tuple(f"randomize/{k}" for k in SCALED if k != "mass")
_MASS_PROP = "inertia/pointmass-weight-lbs[0]"  # the point mass at the CG: (s - 1) x the empty weight
_WIND_PROPS = ("atmosphere/wind-north-fps", "atmosphere/wind-east-fps", "atmosphere/wind-down-fps")
_ACCEL_PROPS = (
    "accelerations/udot-ft_sec2",
    "accelerations/vdot-ft_sec2",
    "accelerations/wdot-ft_sec2",
    "accelerations/pdot-rad_sec2",
    "accelerations/qdot-rad_sec2",
    "accelerations/rdot-rad_sec2",
)
# JSBSim integrates each frame with the derivatives of previous frames, so a multistep method
# mixes the previous frame's surfaces into every step while the autopilot changes them frame by
# frame: an O(dt) departure from the zero-order hold that it approximates. Rectangular Euler for the
# body rates, which the surfaces drive, avoids that; Adams-Bashforth 2 and 3 integrate the smooth
# rest; docs/aircraft.md's cross-validation section has the comparison with all-AB2 against RK4.
_INTEGRATORS = {
    "simulation/integrator/rate/rotational": 1,  # rectangular Euler
    "simulation/integrator/rate/translational": 3,  # Adams-Bashforth 2
    "simulation/integrator/position/rotational": 4,  # Adams-Bashforth 3
    "simulation/integrator/position/translational": 4,  # Adams-Bashforth 3
}


# JSBSim models the aircraft files here do not use: no engines (the book's propeller is an external
# force), contacts, gas cells, sockets or output files, and their aerodynamics take the book's constant
# density, not the standard atmosphere (whose properties keep their load-time values). Off, they cost
# nothing per frame (tools/bench.py --only uav); the motion is the same to the last bit.
UNUSED_MODELS = ("FGInput", "FGOutput", "FGPropulsion", "FGGroundReactions", "FGBuoyantForces", "FGAtmosphere")


def available_aircraft() -> list[str]:
    root = aircraft_root()
    return sorted(p.name for p in root.iterdir() if (p / f"{p.name}.xml").is_file()) if root.is_dir() else []


class _Logger(jsbsim.FGLogger):
    """Silences JSBSim's console chatter (its banner, load messages) but keeps errors for our exceptions."""

    def __init__(self):
        super().__init__()
        self.level = jsbsim.LogLevel.INFO
        self.errors: list[str] = []

    def set_level(self, level):
        self.level = level

    def message(self, message):
        if self.level in (jsbsim.LogLevel.ERROR, jsbsim.LogLevel.FATAL):
            self.errors.append(message.strip())

    def flush(self):
        pass

    def format(self, fmt):
        pass

    def file_location(self, filename, line):
        pass


_LOGGER = _Logger()


def use_quiet_logger() -> None:
    """Make this module's logger JSBSim's logger. JSBSim has one logger for the whole process, so this
    is not done on import: a JSBSimUAV calls it when built (unless quiet=False), or call it yourself."""
    if jsbsim.get_logger() is not _LOGGER:
        jsbsim.set_logger(_LOGGER)


class JSBSimUAV(UAVBackend):
    backend = "jsbsim"

    def __init__(self, aircraft="aerosonde", sim_hz=120.0, batch=None, gains=None, quiet: bool = True):
        """quiet: install the quiet logger (use_quiet_logger); False leaves JSBSim's logger as it is,
        e.g. one of your own, and JSBSim's messages then go wherever it sends them."""
        if quiet:
            use_quiet_logger()
        names = available_aircraft()
        if aircraft not in names:
            raise ValueError(f"unknown aircraft {aircraft!r}; available in {aircraft_root()}: {names}")
        super().__init__(aircraft, sim_hz, batch, gains)
        self.fdms = [self._load(aircraft) for _ in range(self.n)]
        pm = [f.get_property_manager() for f in self.fdms]

        def node(i, name):
            return pm[i].get_node(name)

        self._state_nodes = [[node(i, p) for p in _STATE_PROPS] for i in range(self.n)]
        self._surface_nodes = [[node(i, p) for p in _SURFACE_PROPS] for i in range(self.n)]
        self._command_nodes = [[node(i, p) for p in _COMMAND_PROPS] for i in range(self.n)]
        self._hold_nodes = [node(i, "ap/attitude-hold") for i in range(self.n)]
        self._wind_nodes = [[node(i, p) for p in _WIND_PROPS] for i in range(self.n)]
        self._airframe_nodes = [[node(i, p) for p in (_MASS_PROP, *_SCALE_PROPS)] for i in range(self.n)]
        if any(nd is None for nodes in self._airframe_nodes for nd in nodes):
            raise RuntimeError(f"aircraft {aircraft!r} lacks the airframe properties {_MASS_PROP}, randomize/*")
        self._empty_weight_lbs = self.fdms[0]["inertia/empty-weight-lbs"]
        self._radius_m = self.fdms[0]["inertial/sea-level-radius_ft"] * FT
        # Geocentric latitude and longitude on the flat-earth planet are pn / R and pe / R.
        self._to_si = np.array([self._radius_m, self._radius_m, FT, FT, FT, FT, 1, 1, 1, 1, 1, 1])
        self._apply_gains()
        self._first_step = np.ones(self.n, dtype=bool)  # per FDM: its next step is its first since a reset

    def _load(self, aircraft: str) -> jsbsim.FGFDMExec:
        fdm = jsbsim.FGFDMExec(None)
        fdm.set_debug_level(0)
        fdm.set_aircraft_path(str(aircraft_root()))
        _LOGGER.errors.clear()
        try:
            ok = fdm.load_model(aircraft)
        except Exception as exc:  # JSBSim raises on XML errors
            raise RuntimeError(f"JSBSim could not load aircraft {aircraft!r}: {exc}") from exc
        if not ok:  # the reason is in the errors the quiet logger kept, or in JSBSim's own log
            why = " | ".join(_LOGGER.errors) or "see JSBSim's log"
            raise RuntimeError(f"JSBSim could not load aircraft {aircraft!r}: {why}")
        fdm.set_dt(self.dt)
        # Calm air: JSBSim's IC derives a round-off wind (1e-13 ft/s) from ground and air speed; with
        # the winds model off the total wind stays exactly zero. set_wind switches it on.
        fdm["simulation/models/FGWinds/enabled"] = 0
        for model in UNUSED_MODELS:
            fdm[f"simulation/models/{model}/enabled"] = 0
        return fdm

    def _apply_gains(self):
        for fdm in self.fdms:
            for name, value in self.gains.properties().items():
                fdm[name] = value

    def _write_ic(self, fdm: jsbsim.FGFDMExec, x: np.ndarray) -> None:
        # Each IC setter converts through the IC's other current values (position, orientation, air
        # and ground velocity), so the last bits of a reset depend on the previous episode's. Writing
        # one fixed state a few times first brings the IC to the same fixed point from any history:
        # a reused FDM then starts bit for bit as a fresh one (3 passes sufficed in 600 random
        # histories; 4 for margin, ~10 us).
        for _ in range(_CANONICAL_PASSES):
            self._set_ic(fdm, _CANONICAL_STATE)
        self._set_ic(fdm, x)

    def _set_ic(self, fdm: jsbsim.FGFDMExec, x: np.ndarray) -> None:
        ic = (
            x[0] / self._radius_m,
            x[1] / self._radius_m,
            x[2] / FT,
            x[3] / FT,
            x[4] / FT,
            x[5] / FT,
            x[6],
            x[7],
            x[8],
            x[9],
            x[10],
            x[11],
        )
        for name, value in zip(_IC_PROPS, ic, strict=True):
            fdm[name] = float(value)

    def _reset(self, x, rows):
        for xi, i in zip(x, rows, strict=True):
            fdm = self.fdms[i]
            # The reset restores the system file's non-persistent properties (inputs, commands,
            # autopilot integrators) to zero: a reused FDM starts as a fresh one.
            self._write_ic(fdm, xi)
            fdm.reset_to_initial_conditions(0)
            for name, value in _INTEGRATORS.items():  # the reset restores JSBSim's default mix
                fdm[name] = value
        self._apply_airframe(rows)  # the reset set randomize/* back to 1 too
        self._apply_steady_wind(rows)
        self._first_step[rows] = True

    def _run_ic_in_air(self, fdm: jsbsim.FGFDMExec, i: int, k: int) -> None:
        """run_ic, its integrator history seeded in the air of frame k. run_ic hands JSBSim's winds
        model the initial condition's wind (none: the IC's own wind setters would carry round-off
        from one episode to the next), so the winds model computes the air's total wind first and
        is switched off over run_ic, which then sees that total wind; then the air is written again."""
        self._write_air(i, k)
        self._rerun(fdm)
        fdm["simulation/models/FGWinds/enabled"] = 0
        fdm.run_ic()
        fdm["simulation/models/FGWinds/enabled"] = 1
        self._write_air(i, k)

    def _apply_airframe(self, rows):
        for i in rows:
            nodes = self._airframe_nodes[i]
            s = np.ones(len(SCALED)) if self._scales is None else self._scales[i]
            nodes[0].set_double_value(float((s[0] - 1.0) * self._empty_weight_lbs))
            for nd, v in zip(nodes[1:], s[1:], strict=True):
                nd.set_double_value(float(v))

    def _apply_steady_wind(self, rows):
        # The winds model stays off in calm air (see _load); on, it holds the air mass's velocity,
        # and the autopilot's scaler takes the airspeed (ap/in-wind; the reset sets it back to 0).
        calm = self._air is None
        for i in rows:
            fdm = self.fdms[i]
            fdm["simulation/models/FGWinds/enabled"] = 0 if calm else 1
            fdm["ap/in-wind"] = 0 if calm else 1
            if not calm:
                for nd, v in zip(self._wind_nodes[i], self._steady[i], strict=True):
                    nd.set_double_value(float(v) / FT)

    def _write_air(self, i: int, k: int) -> None:
        """The wind properties of UAV i: the steady wind, plus gust k in north-east-down at the
        present attitude (JSBSim computes a frame's derivatives at the end of the frame before)."""
        w = self._steady[i]
        if self._gusts is None:
            air = (float(w[0]), float(w[1]), float(w[2]))
        else:
            sn = self._state_nodes[i]
            phi, theta, psi = (sn[j].get_double_value() for j in (6, 7, 8))
            cf, sf, ct, st = math.cos(phi), math.sin(phi), math.cos(theta), math.sin(theta)
            cp, sp = math.cos(psi), math.sin(psi)
            x, y, z = self._gusts[i, k]
            air = (
                w[0] + ct * cp * x + (sf * st * cp - cf * sp) * y + (cf * st * cp + sf * sp) * z,
                w[1] + ct * sp * x + (sf * st * sp + cf * cp) * y + (cf * st * sp - sf * cp) * z,
                w[2] - st * x + sf * ct * y + cf * ct * z,
            )
            self._air[i] = air
        for nd, v in zip(self._wind_nodes[i], air, strict=True):
            nd.set_double_value(v / FT)

    @staticmethod
    def _rerun(fdm: jsbsim.FGFDMExec) -> None:
        """The derivatives at the present state with the present inputs, time standing still."""
        fdm.suspend_integration()
        fdm.run()
        fdm.resume_integration()

    def _run(self, hold: float, nodes: list, inputs: np.ndarray, frames: int) -> None:
        """Engage (hold = 1) or disengage the autopilot, write the inputs, run the frames. Each step
        first re-evaluates the derivatives with the new inputs (the first after a reset through
        run_ic: see the module docstring). With gusts, frame f's gust is written before the run
        that computes its derivatives, at the attitude of the frame before: one frame (1/sim_hz s)
        of lag in the gust's rotation, none in its sequence."""
        gusty = self._gusts is not None
        for i, fdm in enumerate(self.fdms):
            k0 = int(self._gust_frame[i])
            self._hold_nodes[i].set_double_value(hold)
            for nd, value in zip(nodes[i], inputs[i], strict=True):
                nd.set_double_value(float(value))
            if self._first_step[i]:
                if self._air is None:
                    fdm.run_ic()
                else:
                    self._run_ic_in_air(fdm, i, k0)
            else:
                if gusty:
                    self._write_air(i, k0)
                self._rerun(fdm)
            run = fdm.run
            for f in range(frames):
                if gusty and f + 1 < frames:
                    self._write_air(i, k0 + f + 1)
                run()
        if gusty:
            self._gust_frame += frames
        self._first_step[:] = False

    def _run_surfaces(self, u, frames):
        self._run(0.0, self._surface_nodes, u, frames)

    def _run_attitude(self, cmd, frames):
        self._run(1.0, self._command_nodes, cmd, frames)

    def _state(self):
        x = np.array([[nd.get_double_value() for nd in nodes] for nodes in self._state_nodes])
        x *= self._to_si
        psi = x[:, 8]
        psi[psi > np.pi] -= 2 * np.pi  # JSBSim reports psi in [0, 2 pi)
        return x

    def _surfaces(self):
        return np.array([[nd.get_double_value() for nd in nodes] for nodes in self._surface_nodes])

    def _accelerations(self, x, u):
        out = np.empty((self.n, 6))
        for i, fdm in enumerate(self.fdms):
            self._hold_nodes[i].set_double_value(0.0)
            for nd, value in zip(self._surface_nodes[i], u[i], strict=True):
                nd.set_double_value(float(value))
            self._write_ic(fdm, x[i])
            fdm.run_ic()
            out[i] = [fdm[p] for p in _ACCEL_PROPS]
        out[:, :3] *= FT
        return out
