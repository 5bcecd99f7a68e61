"""The reference ODE model behind the UAV interface: RK4 at sim_hz, batched, Python autopilot
(backend "ode"), or the same model compiled with numba (backend "ode_numba", jsbsim_env.simulation.ode_kernel)."""

from __future__ import annotations

import numpy as np

from ..geometry import ned_to_body
from . import ode
from .airframe import scaled_params
from .autopilot import AttitudeAutopilot
from .backend import UAVBackend, wrap_angle
from .params import ODE_AIRCRAFT


class OdeUAV(UAVBackend):
    backend = "ode"

    def __init__(self, aircraft="aerosonde", sim_hz=120.0, batch=None, gains=None):
        if aircraft not in ODE_AIRCRAFT:
            raise ValueError(f"unknown aircraft {aircraft!r} for the ODE backend; available: {sorted(ODE_AIRCRAFT)}")
        super().__init__(aircraft, sim_hz, batch, gains)
        self.params = ODE_AIRCRAFT[aircraft]
        self._P = self.params  # with the airframe factors applied (set_airframe)
        self.autopilot = AttitudeAutopilot(self.gains, self.n, self.params.g)
        self._x = np.zeros((self.n, 12))
        self._delta = np.zeros((self.n, 4))

    def _reset(self, x, rows):
        x[:, 8] = wrap_angle(x[:, 8])
        self._x[rows] = x
        self._delta[rows] = 0.0
        self.autopilot.reset(rows)

    def _integrate(self, delta, wind):
        with np.errstate(all="ignore"):  # divergence is reported by the envelope check
            self._x = ode.rk4(self._x, delta, self.dt, self._P, wind)
        self._delta = delta

    def _run_surfaces(self, u, frames):
        for _ in range(frames):
            self._integrate(u, self._frame_air(self._x))
        self._x[:, 8] = wrap_angle(self._x[:, 8])

    def _run_attitude(self, cmd, frames):
        for _ in range(frames):
            x = self._x
            wind = self._frame_air(x)
            wind_body = None if wind is None else ned_to_body(x[:, 6], x[:, 7], x[:, 8], wind)
            self._integrate(self.autopilot(x, cmd, self.dt, wind_body), wind)
        self._x[:, 8] = wrap_angle(self._x[:, 8])

    def _state(self):
        return self._x.copy()

    def _surfaces(self):
        return self._delta.copy()

    def _apply_gains(self):
        self.autopilot.gains = self.gains

    def _apply_airframe(self, rows):
        self._P = self.params if self._scales is None else scaled_params(self.params, self._scales)

    def _apply_steady_wind(self, rows):
        """Nothing to hand over: every frame reads the wind (UAVBackend._frame_air)."""

    def _accelerations(self, x, u):
        self._x = x.copy()
        wind = self._steady if self._steady.any() else None  # in the steady wind, without gusts
        return ode.derivatives(x, u, self._P, wind)[:, 3:12][:, [0, 1, 2, 6, 7, 8]]


class CompiledOdeUAV(OdeUAV):
    """The same equations and autopilot, a whole agent step in one compiled call (needs numba)."""

    backend = "ode_numba"

    def __init__(self, aircraft="aerosonde", sim_hz=120.0, batch=None, gains=None):
        try:
            from . import ode_kernel
        except ImportError as e:
            raise ImportError(f"backend 'ode_numba' needs numba (pip install 'majppo[fast]'): {e}") from None
        super().__init__(aircraft, sim_hz, batch, gains)
        self.kernel = ode_kernel
        self._book = ode_kernel.pack_params(self.params)
        self._packed = [self._book] * self.n  # each aircraft's parameter set
        self._apply_airframe(np.arange(self.n))
        self._apply_gains()

    def _apply_airframe(self, rows):
        super()._apply_airframe(rows)
        for i in rows:
            s = None if self._scales is None else self._scales[i]
            book = s is None or (s == 1.0).all()
            self._packed[i] = self._book if book else self.kernel.pack_params(scaled_params(self.params, s))
        if all(p is self._book for p in self._packed):  # one compiled call for every aircraft
            self._groups = [(slice(None), self._book)]
        else:  # the kernel takes one parameter set: a call per aircraft
            self._groups = [(slice(i, i + 1), p) for i, p in enumerate(self._packed)]

    def _apply_gains(self):
        super()._apply_gains()
        self._packed_gains = self.kernel.pack_gains(self.gains, self.params.g)

    def _kernel_air(self, frames):
        """The steady wind, this step's gusts (length 0: none) and the array the last frame's air goes to."""
        if self._gusts is None:
            gusts = np.zeros((self.n, 0, 3))
        else:  # each aircraft's next frames (episodes of a batch may be at different times)
            k = self._gust_frame[:, None] + np.arange(frames)
            gusts = np.ascontiguousarray(self._gusts[np.arange(self.n)[:, None], k])
            self._gust_frame += frames
        return self._steady, gusts, np.zeros((self.n, 3))

    def _kept_air(self, air):
        self._air = None if self._gusts is None and not self._steady.any() else air

    def _run_surfaces(self, u, frames):
        self._x = np.ascontiguousarray(self._x, dtype=float)
        steady, gusts, air = self._kernel_air(frames)
        u = np.ascontiguousarray(u, dtype=float)
        for k, P in self._groups:
            self.kernel.run_surfaces(self._x[k], u[k], frames, self.dt, P, steady[k], gusts[k], air[k])
        self._kept_air(air)
        self._delta = u.copy()
        self._x[:, 8] = wrap_angle(self._x[:, 8])

    def _run_attitude(self, cmd, frames):
        ap = self.autopilot
        self._x = np.ascontiguousarray(self._x, dtype=float)
        self._delta = np.zeros((self.n, 4))
        steady, gusts, air = self._kernel_air(frames)
        cmd = np.ascontiguousarray(cmd, dtype=float)
        G = self._packed_gains
        for k, P in self._groups:
            self.kernel.run_attitude(
                self._x[k],
                cmd[k],
                frames,
                self.dt,
                P,
                G,
                ap.integral[k],
                ap.last_unclipped[k],
                self._delta[k],
                steady[k],
                gusts[k],
                air[k],
            )
        self._kept_air(air)
        self._x[:, 8] = wrap_angle(self._x[:, 8])
