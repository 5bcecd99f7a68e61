"""One interface over the UAV simulation backends (JSBSim and the reference ODE model); ``UAV``, the
factory, is jsbsim_env.simulation.uav's.

    uav = UAV(backend="jsbsim", aircraft="aerosonde", sim_hz=120)   # or backend="ode"
    uav.reset(state)                  # [pn, pe, h, u, v, w, phi, theta, psi, p, q, r], SI, rad
    uav.step_surfaces(np.array([de, da, dr, dt]), seconds=0.1)          # open loop
    uav.step_attitude(np.array([theta_cmd, phi_cmd, throttle]), seconds=0.5)   # through the autopilot
    uav.state

With ``batch=N`` every array gains a leading axis of N aircraft (N FDMs for JSBSim, one vectorised
integration for the ODE). Both backends hold the inputs over each frame (zero-order hold) and run
the autopilot once per frame on the state at the frame's start.

    uav.set_wind(steady=[0.0, 10.0, 0.0], gusts=seq)   # north-east-down air mass, body-frame gusts
    uav.airspeed                                       # |V_a|, relative to the air

Both backends fly the same air (jsbsim_env.simulation.wind): in each frame the air mass moves at the steady
wind plus that frame's gust turned from the body frame (at the frame's starting attitude) into
north-east-down, held over the frame (JSBSim's wind properties; the ODE's aerodynamics, section 4.4).

    uav.set_airframe([1.1, 0.9, 1.0, 1.0, 1.0, 1.0, 1.0])   # factors on jsbsim_env.simulation.airframe.SCALED
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod

import numpy as np

from ..geometry import body_to_ned, ned_to_body
from .airframe import SCALED
from .autopilot import AutopilotGains

STATE_NAMES = ("pn", "pe", "h", "u", "v", "w", "phi", "theta", "psi", "p", "q", "r")
SURFACE_NAMES = ("delta_e", "delta_a", "delta_r", "delta_t")
COMMAND_NAMES = ("theta_cmd", "phi_cmd", "throttle")

# Documented input limits: commands beyond them are clipped.
SURFACE_LOW = np.array([-1.0, -1.0, -1.0, 0.0])  # rad, rad, rad, [0, 1]
SURFACE_HIGH = np.array([1.0, 1.0, 1.0, 1.0])
# PX4's FW_P_LIM_MIN/MAX (+-45 deg) and FW_R_LIM (50 deg) of the same controller generation.
COMMAND_LOW = np.array([-math.radians(45.0), -math.radians(50.0), 0.0])
COMMAND_HIGH = np.array([math.radians(45.0), math.radians(50.0), 1.0])

# The valid envelope of both models: beyond it the book's equations (Euler angles, alpha and beta
# from Va) are singular or the quasi-linear aerodynamics mean nothing.
ENVELOPE = {"airspeed_min": 1.0, "airspeed_max": 150.0, "rate_max": 30.0, "theta_max": math.radians(85.0)}


class SimulationDiverged(RuntimeError):
    """The state left the valid envelope or turned non-finite; ``index`` lists the aircraft,
    ``reasons`` why each left it."""

    def __init__(self, reason: str, index: np.ndarray, state: np.ndarray, reasons: list[str] | None = None):
        super().__init__(reason)
        self.reason = reason
        self.index = index
        self.state = state
        self.reasons = reasons or []


def envelope_violation(x: np.ndarray, air: np.ndarray | None = None) -> tuple[np.ndarray, list[str]]:
    """Indices of aircraft outside the envelope and, for each, why. x is (n, 12); air (n, 3) the
    north-east-down air velocity they fly in (None: calm), against which the airspeed is measured."""
    with np.errstate(invalid="ignore", over="ignore"):
        Vr = x[:, 3:6]
        if air is not None:
            Vr = Vr - ned_to_body(x[:, 6], x[:, 7], x[:, 8], air)
        V2 = np.einsum("ij,ij->i", Vr, Vr)
        ok = (
            (V2 >= ENVELOPE["airspeed_min"] ** 2)
            & (V2 <= ENVELOPE["airspeed_max"] ** 2)
            & (np.abs(x[:, 9:12]).max(axis=1) <= ENVELOPE["rate_max"])
            & (np.abs(x[:, 7]) <= ENVELOPE["theta_max"])
            & np.isfinite(x).all(axis=1)
        )  # NaN fails every comparison above too
    if ok.all():  # the hot path: one vectorised test per step
        return np.empty(0, dtype=int), []
    bad = np.nonzero(~ok)[0]
    reasons = []
    for i in bad:
        xi = x[i]
        Va = float(np.sqrt(V2[i])) if np.isfinite(V2[i]) else float("nan")
        if not np.isfinite(xi).all():
            reasons.append("state is not finite")
        elif Va < ENVELOPE["airspeed_min"]:
            reasons.append(f"airspeed {Va:.2f} m/s below {ENVELOPE['airspeed_min']} m/s")
        elif Va > ENVELOPE["airspeed_max"]:
            reasons.append(f"airspeed {Va:.1f} m/s above {ENVELOPE['airspeed_max']} m/s")
        elif np.abs(xi[9:12]).max() > ENVELOPE["rate_max"]:
            reasons.append(f"body rate {np.abs(xi[9:12]).max():.1f} rad/s above {ENVELOPE['rate_max']} rad/s")
        else:
            reasons.append(
                f"|theta| {math.degrees(abs(xi[7])):.1f} deg above "
                f"{math.degrees(ENVELOPE['theta_max']):.0f} deg (Euler singularity)"
            )
    return bad, reasons


def _as_batch(name: str, value, n: int, width: int, batched: bool) -> np.ndarray:
    a = np.asarray(value, dtype=float)
    expected = (n, width) if batched else (width,)
    if a.shape != expected:
        raise ValueError(f"{name} must have shape {expected}, got {a.shape}")
    if not np.isfinite(a).all():
        raise ValueError(f"{name} must be finite, got {a.tolist()}")
    return a.reshape(n, width)


class UAVBackend(ABC):
    """Shared validation, clipping, timing and envelope checks; subclasses integrate."""

    backend = ""

    def __init__(
        self,
        aircraft: str = "aerosonde",
        sim_hz: float = 120.0,
        batch: int | None = None,
        gains: AutopilotGains | dict | None = None,
    ):
        if not (isinstance(sim_hz, (int, float)) and math.isfinite(sim_hz) and 10 <= sim_hz <= 2000):
            raise ValueError(f"sim_hz must be a number in [10, 2000], got {sim_hz!r}")
        if batch is not None and (not isinstance(batch, int) or batch < 1):
            raise ValueError(f"batch must be None or a positive int, got {batch!r}")
        self.aircraft = aircraft
        self.sim_hz = float(sim_hz)
        self.dt = 1.0 / self.sim_hz
        self.batched = batch is not None
        self.n = batch or 1
        self.gains = gains if isinstance(gains, AutopilotGains) else AutopilotGains.from_dict(gains)
        # Per aircraft, so that a batch can hold episodes at different times (reset(rows=...)).
        self._time = np.zeros(self.n)  # s since its reset
        self._valid = np.zeros(self.n, dtype=bool)  # reset, and not diverged since
        self._steady = np.zeros((self.n, 3))
        self._gusts = None  # (n, frames, 3) body-frame gusts, one per frame from set_wind on
        self._gust_frame = np.zeros(self.n, dtype=int)  # each aircraft's next frame of its sequence
        self._air = None  # (n, 3) north-east-down air velocity of the last frame; None: calm
        self._scales = None  # (n, len(SCALED)) airframe factors; None: the book's airframe

    # -- public interface -------------------------------------------------------------------
    def reset(self, state, rows=None) -> np.ndarray:
        """Start the aircraft at `state`; rows (batched only): the indices of the aircraft to reset,
        state (len(rows), 12), while the others fly on. Returns the whole batch's state."""
        idx = self._rows(rows)
        x = _as_batch("state", state, len(idx), 12, self.batched)
        bad, reasons = envelope_violation(x, None if self._air is None else self._steady[idx])
        if bad.size:
            raise ValueError(f"initial state of aircraft {idx[bad].tolist()} is outside the valid envelope: {reasons}")
        self._reset(x.copy(), idx)
        self._time[idx] = 0.0
        self._valid[idx] = True
        return self.state

    @property
    def sim_time(self) -> float:
        """Seconds since the reset (batched: of the aircraft reset longest ago)."""
        return float(self._time.max())

    def _rows(self, rows) -> np.ndarray:
        if rows is None:
            return np.arange(self.n)
        if not self.batched:
            raise ValueError("rows: only a batched UAV (batch=n) resets some of its aircraft")
        idx = np.asarray(rows)
        if idx.dtype == bool:
            idx = np.nonzero(idx)[0] if idx.shape == (self.n,) else None
        if idx is None or idx.ndim != 1 or idx.dtype.kind not in "iu" or ((idx < 0) | (idx >= self.n)).any():
            raise ValueError(f"rows must be aircraft indices in [0, {self.n}) or a mask of {self.n}, got {rows!r}")
        return idx

    def step_surfaces(self, surfaces, seconds: float = 0.1) -> np.ndarray:
        """Open loop: hold [de, da, dr, dt] (rad, rad, rad, [0, 1]) for `seconds`."""
        u = _as_batch("surfaces", surfaces, self.n, 4, self.batched)
        u = np.minimum(np.maximum(u, SURFACE_LOW), SURFACE_HIGH)
        return self._advance(self._run_surfaces, u, seconds)

    def step_attitude(self, commands, seconds: float = 0.5) -> np.ndarray:
        """Closed loop: hold [theta_cmd, phi_cmd, throttle] (rad, rad, [0, 1]) for `seconds`."""
        c = _as_batch("commands", commands, self.n, 3, self.batched)
        c = np.minimum(np.maximum(c, COMMAND_LOW), COMMAND_HIGH)
        return self._advance(self._run_attitude, c, seconds)

    def set_wind(self, steady=None, gusts=None, rows=None) -> None:
        """The air from the next frame on: steady (3,) (or (n, 3) batched) the air mass's velocity,
        north-east-down, m/s; gusts (frames, 3) (or (n, frames, 3)) body-frame gusts [u, v, w] in
        m/s, one per frame, consumed as the model steps (jsbsim_env.simulation.wind.DrydenGusts). No argument:
        calm. The wind stays over resets until set again. rows (batched): set the air of these
        aircraft alone, steady (len(rows), 3), gusts (len(rows), frames, 3) with as many frames as
        the others' (or none if they have none)."""
        idx = self._rows(rows)
        steady = np.zeros((len(idx), 3) if self.batched else 3) if steady is None else steady
        self._steady[idx] = _as_batch("wind steady", steady, len(idx), 3, self.batched)
        if gusts is None:
            if rows is not None and self._gusts is not None:
                raise ValueError("gusts: the other aircraft fly gusts; give these rows theirs too")
            self._gusts = None
        else:
            g = np.asarray(gusts, dtype=float)
            g = g if self.batched else g[None]
            if g.ndim != 3 or g.shape[0] != len(idx) or g.shape[2] != 3 or not np.isfinite(g).all():
                raise ValueError(f"gusts must be finite, of shape {'(n, ' if self.batched else '('}frames, 3)")
            if rows is None or self._gusts is None or self._gusts.shape[1] != g.shape[1]:
                if rows is not None and len(idx) < self.n and self._gusts is not None:
                    raise ValueError(
                        f"gusts: {g.shape[1]} frames, where the other aircraft's sequences have {self._gusts.shape[1]}"
                    )
                self._gusts = np.zeros((self.n, g.shape[1], 3))
            self._gusts[idx] = g
        self._gust_frame[idx] = 0
        if self._gusts is None and not self._steady.any():
            self._air = None
        else:
            if self._air is None:
                self._air = self._steady.copy()
            self._air[idx] = self._steady[idx]
        self._apply_steady_wind(idx)

    def set_airframe(self, scales=None, rows=None) -> None:
        """Each aircraft's parameters times factors (len(SCALED),) (or (n, len(SCALED)) batched), in
        the order of jsbsim_env.simulation.airframe.SCALED (mass, inertia, C_L_alpha, ...), from now on and
        over resets until set again; None: the book's airframe. rows (batched): these aircraft alone,
        scales (len(rows), len(SCALED))."""
        idx = self._rows(rows)
        if scales is None:
            if self._scales is not None:
                self._scales[idx] = 1.0
                if rows is None or (self._scales == 1.0).all():
                    self._scales = None
        else:
            a = _as_batch("airframe scales", scales, len(idx), len(SCALED), self.batched)
            if (a <= 0).any():
                raise ValueError(f"airframe scales must be positive, got {a.tolist()}")
            if self._scales is None:
                self._scales = np.ones((self.n, len(SCALED)))
            self._scales[idx] = a
        self._apply_airframe(idx)

    @property
    def air(self) -> np.ndarray | None:
        """The air's north-east-down velocity (m/s) in the last frame (at a reset: the steady wind),
        (n, 3) batched; None in calm air."""
        if self._air is None:
            return None
        a = self._air.copy()
        return a if self.batched else a[0]

    @property
    def airspeed(self) -> np.ndarray:
        """|V_a|: the speed relative to the air of the last frame (section 4.4); in calm air |[u, v, w]|."""
        x = self._state()
        if self._air is None:
            V = np.sqrt((x[:, 3:6] ** 2).sum(axis=1))
        else:
            V = np.linalg.norm(x[:, 3:6] - ned_to_body(x[:, 6], x[:, 7], x[:, 8], self._air), axis=1)
        return V if self.batched else V[0]

    def _frame_air(self, x: np.ndarray) -> np.ndarray | None:
        """(n, 3) north-east-down air velocity of the next frame from state x (None: calm), which it
        consumes from the gust sequences."""
        if self._gusts is None:
            return self._air  # steady or calm
        g = self._gusts[np.arange(self.n), self._gust_frame]
        self._gust_frame += 1
        self._air = self._steady + body_to_ned(x[:, 6], x[:, 7], x[:, 8], g)
        return self._air

    @property
    def state(self) -> np.ndarray:
        x = self._state()
        return x if self.batched else x[0]

    @property
    def surfaces(self) -> np.ndarray:
        """The [de, da, dr, dt] applied in the last frame."""
        s = self._surfaces()
        return s if self.batched else s[0]

    def set_gains(self, gains: AutopilotGains | dict) -> None:
        self.gains = gains if isinstance(gains, AutopilotGains) else AutopilotGains.from_dict(gains)
        self._apply_gains()

    def accelerations(self, state, surfaces) -> np.ndarray:
        """[du, dv, dw, dp, dq, dr]/dt at a state with surfaces held, without advancing time."""
        x = _as_batch("state", state, self.n, 12, self.batched)
        u = _as_batch("surfaces", surfaces, self.n, 4, self.batched)
        a = self._accelerations(x, np.clip(u, SURFACE_LOW, SURFACE_HIGH))
        self._valid[:] = False  # the model now holds this state: reset before stepping again
        return a if self.batched else a[0]

    # -- shared mechanics ---------------------------------------------------------------------
    def _frames(self, seconds: float) -> int:
        if not (isinstance(seconds, (int, float)) and math.isfinite(seconds) and seconds > 0):
            raise ValueError(f"seconds must be a positive finite number, got {seconds!r}")
        frames = round(seconds * self.sim_hz)
        if frames < 1 or abs(frames - seconds * self.sim_hz) > 1e-6 * max(1.0, frames):
            raise ValueError(f"seconds={seconds} is not a whole number of frames at sim_hz={self.sim_hz:g}")
        return frames

    def _advance(self, run, inputs: np.ndarray, seconds: float) -> np.ndarray:
        if not self._valid.all():
            rows = np.nonzero(~self._valid)[0].tolist()
            raise RuntimeError(f"call reset(state) before stepping{f' (aircraft {rows})' if self.batched else ''}")
        frames = self._frames(seconds)
        if self._gusts is not None and (self._gust_frame + frames > self._gusts.shape[1]).any():
            raise RuntimeError(f"the gust sequence of {self._gusts.shape[1]} frames is used up: set_wind again")
        run(inputs, frames)
        self._time += frames * self.dt
        x = self._state()
        bad, reasons = envelope_violation(x, self._air)
        if bad.size:  # the others flew on: only these must be reset before the next step
            self._valid[bad] = False
            detail = "; ".join(f"UAV {i}: {why}" for i, why in zip(bad.tolist(), reasons, strict=True))
            raise SimulationDiverged(f"simulation diverged at t={self._time[bad[0]]:.2f} s: {detail}", bad, x, reasons)
        return x if self.batched else x[0]

    # -- backend hooks ------------------------------------------------------------------------
    @abstractmethod
    def _reset(self, x: np.ndarray, rows: np.ndarray) -> None:
        """Start the aircraft `rows` at x (len(rows), 12)."""

    @abstractmethod
    def _run_surfaces(self, u: np.ndarray, frames: int) -> None: ...

    @abstractmethod
    def _run_attitude(self, cmd: np.ndarray, frames: int) -> None: ...

    @abstractmethod
    def _state(self) -> np.ndarray: ...

    @abstractmethod
    def _surfaces(self) -> np.ndarray: ...

    @abstractmethod
    def _apply_gains(self) -> None: ...

    @abstractmethod
    def _accelerations(self, x: np.ndarray, u: np.ndarray) -> np.ndarray: ...

    @abstractmethod
    def _apply_airframe(self, rows: np.ndarray) -> None:
        """Hand the airframe factors of `rows` (self._scales; None: the book's) to the model."""

    @abstractmethod
    def _apply_steady_wind(self, rows: np.ndarray) -> None:
        """Hand the steady wind of `rows` (self._steady; calm: self._air is None) to the model."""


def wrap_angle(a):
    """Wrap to (-pi, pi]."""
    return np.pi - np.mod(np.pi - np.asarray(a), 2 * np.pi)
