"""The paper's attitude autopilot (Appendix B): PX4's 2016 fixed-wing attitude controller.

The same loop runs in two places: in JSBSim as the channels of
``aircraft/aerosonde/Systems/attitude-autopilot.xml``, and here, vectorised over a batch of
aircraft, for the reference ODE model. Both evaluate, every simulation frame, on the state at the
start of the frame:

    scaler = V_trim / max(V, V_min)
    roll : p_sp = clip((phi_sp - phi) / r_Tc, +-r_rmax)
    pitch: q_sp = cos(phi) clip((theta_sp - theta) / p_Tc, -p_rmax_neg, p_rmax_pos) + turn offset
    yaw  : r_sp = -sin(phi) theta_dot_sp                       (coordinated-turn term disabled)
    u    = k_ff scaler rate_sp + k_p scaler^2 e + clamp(I, +-IMAX), clipped to [-1, 1]
           (yaw: (k_ff r_sp + k_p e + I) scaler^2), I += k_i e dt scaler frozen at saturation
    delta_e = -u_pitch, delta_a = +u_roll, delta_r = -u_yaw, delta_t = throttle command
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields

import numpy as np

FT = 0.3048
COS_80 = math.cos(math.radians(80.0))


@dataclass(frozen=True)
class AutopilotGains:
    """Gains and limits, the paper's Tables A1-A3 (PX4 parameter names in comments). SI, rad."""

    pitch_tc: float = 0.4  # FW_P_TC, s
    pitch_kp: float = 0.08  # FW_PR_P
    pitch_ki: float = 0.02  # FW_PR_I
    pitch_kff: float = 0.5  # FW_PR_FF
    pitch_imax: float = 0.4  # FW_PR_IMAX
    pitch_rmax_pos: float = math.radians(60.0)  # FW_P_RMAX_POS, rad/s
    pitch_rmax_neg: float = math.radians(60.0)  # FW_P_RMAX_NEG, rad/s (a magnitude)
    roll_tc: float = 0.4  # FW_R_TC, s
    roll_kp: float = 0.05  # FW_RR_P
    roll_ki: float = 0.01  # FW_RR_I
    roll_kff: float = 0.5  # FW_RR_FF
    roll_imax: float = 0.2  # FW_RR_IMAX
    roll_rmax: float = math.radians(70.0)  # FW_R_RMAX, rad/s
    yaw_kp: float = 0.05  # FW_YR_P
    yaw_ki: float = 0.0  # FW_YR_I
    yaw_kff: float = 0.3  # FW_YR_FF
    yaw_imax: float = 0.2  # FW_YR_IMAX
    airspeed_trim: float = 40.0  # scaler reference, m/s: the mission speed V_target
    airspeed_min: float = 15.0  # scaler floor, m/s: a stall margin

    @classmethod
    def from_dict(cls, values: dict | None) -> AutopilotGains:
        values = dict(values or {})
        known = [f.name for f in fields(cls)]
        bad = sorted(set(values) - set(known))
        if bad:
            raise ValueError(f"unknown autopilot gain(s) {bad}; known: {known}")
        for k, v in values.items():
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"autopilot gain {k}={v!r}: must be a finite number >= 0")
        for k in ("pitch_tc", "roll_tc", "airspeed_trim", "airspeed_min"):
            if k in values and values[k] <= 0:
                raise ValueError(f"autopilot gain {k}={values[k]!r}: must be > 0")
        return cls(**values)

    def properties(self) -> dict[str, float]:
        """The JSBSim properties of the autopilot system file that hold these gains."""
        d = asdict(self)
        props = {}
        for axis in ("pitch", "roll", "yaw"):
            for k in ("kp", "ki", "kff", "imax"):
                props[f"ap/{axis}/{k}"] = d[f"{axis}_{k}"]
        props.update(
            {
                "ap/pitch/tc-s": self.pitch_tc,
                "ap/roll/tc-s": self.roll_tc,
                "ap/pitch/rmax-pos-rad_sec": self.pitch_rmax_pos,
                "ap/pitch/rmax-neg-rad_sec": self.pitch_rmax_neg,
                "ap/roll/rmax-rad_sec": self.roll_rmax,
                "ap/airspeed-trim-fps": self.airspeed_trim / FT,
                "ap/airspeed-min-fps": self.airspeed_min / FT,
            }
        )
        return props


class AttitudeAutopilot:
    """The loop above for a batch of n aircraft, with its integrator state."""

    def __init__(self, gains: AutopilotGains, n: int, g: float = 9.81):
        self.gains = gains
        self.g = g
        self.integral = np.zeros((n, 3))  # roll, pitch, yaw
        self.last_unclipped = np.zeros((n, 3))

    def reset(self, rows=slice(None)) -> None:
        """Zero the integrators of the aircraft `rows` (all by default)."""
        self.integral[rows] = 0.0
        self.last_unclipped[rows] = 0.0

    def _integrate(self, k: int, inc: np.ndarray) -> None:
        # Anti-windup: the integrator may only move towards the centre while saturated.
        last = self.last_unclipped[:, k]
        inc = np.where(last > 1.0, np.minimum(inc, 0.0), np.where(last < -1.0, np.maximum(inc, 0.0), inc))
        self.integral[:, k] += inc

    def __call__(self, x: np.ndarray, cmd: np.ndarray, dt: float, wind_body: np.ndarray | None = None) -> np.ndarray:
        """Surfaces [de, da, dr, dt] for states x (n, 12) and commands [theta, phi, throttle] (n, 3),
        the air moving at wind_body (n, 3) in the body frame (None: calm), against which the scaler
        measures the airspeed."""
        G = self.gains
        phi, theta = x[:, 6], x[:, 7]
        p, q, r = x[:, 9], x[:, 10], x[:, 11]
        uvw = x[:, 3:6] if wind_body is None else x[:, 3:6] - wind_body
        V = np.maximum(np.sqrt(uvw[:, 0] ** 2 + uvw[:, 1] ** 2 + uvw[:, 2] ** 2), G.airspeed_min)
        scaler = G.airspeed_trim / V
        out = np.empty((x.shape[0], 4))

        p_sp = np.clip((cmd[:, 1] - phi) / G.roll_tc, -G.roll_rmax, G.roll_rmax)
        e = p_sp - p
        self._integrate(0, G.roll_ki * e * dt * scaler)
        u = (
            G.roll_kff * scaler * p_sp
            + G.roll_kp * scaler**2 * e
            + np.clip(self.integral[:, 0], -G.roll_imax, G.roll_imax)
        )
        self.last_unclipped[:, 0] = u
        out[:, 1] = np.clip(u, -1.0, 1.0)

        theta_dot_sp = np.clip((cmd[:, 0] - theta) / G.pitch_tc, -G.pitch_rmax_neg, G.pitch_rmax_pos)
        cphi = np.cos(phi)
        # Turn offset |g/V tan(phi_c) sin(phi_c)|, roll clamped to +-80 deg (or [100, 180] deg when
        # inverted, where it is negated): with C = max(|cos phi|, cos 80 deg) it is (g/V)(1 - C^2)/C.
        C = np.maximum(np.abs(cphi), COS_80)
        turn_offset = np.where(cphi < 0.0, -1.0, 1.0) * (self.g / V) * (1.0 - C**2) / C
        q_sp = cphi * theta_dot_sp + turn_offset
        e = q_sp - q
        self._integrate(1, G.pitch_ki * e * dt * scaler)
        u = (
            G.pitch_kff * scaler * q_sp
            + G.pitch_kp * scaler**2 * e
            + np.clip(self.integral[:, 1], -G.pitch_imax, G.pitch_imax)
        )
        self.last_unclipped[:, 1] = u
        out[:, 0] = -np.clip(u, -1.0, 1.0)

        r_sp = -np.sin(phi) * theta_dot_sp
        e = r_sp - r
        self._integrate(2, G.yaw_ki * e * dt)
        u = (G.yaw_kff * r_sp + G.yaw_kp * e + np.clip(self.integral[:, 2], -G.yaw_imax, G.yaw_imax)) * scaler**2
        self.last_unclipped[:, 2] = u
        out[:, 2] = -np.clip(u, -1.0, 1.0)

        out[:, 3] = np.clip(cmd[:, 2], 0.0, 1.0)
        return out
