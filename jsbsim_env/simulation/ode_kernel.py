"""The reference ODE model compiled: jsbsim_env.simulation.ode's equations and jsbsim_env.simulation.autopilot's loop,
written once more per aircraft in scalars for numba (needs numba: the extra ``majppo[fast]``).

jsbsim_env.simulation.ode stays the readable reference, symbol for symbol with the book; this module repeats it
line for line so the two can be compared (tests/test_ode_kernel.py: they agree to round-off). The
numpy model pays its per-call overhead on every RK4 stage of every frame, which at a batch of 3 is
most of its cost; here a whole agent step (all frames, all aircraft) is one compiled call.
"""

from __future__ import annotations

from collections import namedtuple
from dataclasses import asdict, fields

import numpy as np
from numba import njit

from .autopilot import COS_80, AutopilotGains
from .params import AircraftParams

_P = namedtuple("_P", [f.name for f in fields(AircraftParams)] + ["AR"] + [f"G{k}" for k in range(9)])
_G = namedtuple("_G", [f.name for f in fields(AutopilotGains)] + ["g"])


def pack_params(P: AircraftParams) -> tuple:
    return _P(*(float(v) for v in asdict(P).values()), float(P.AR), *(float(v) for v in P.gammas))


def pack_gains(G: AutopilotGains, g: float) -> tuple:
    return _G(*(float(v) for v in asdict(G).values()), float(g))


@njit(cache=True, error_model="numpy")
def _ned_to_body(x, wn, wb):
    """wb = R_v^b(phi, theta, psi) wn, the air's velocity in the body frame (geometry.ned_to_body)."""
    cf, sf, ct, st = np.cos(x[6]), np.sin(x[6]), np.cos(x[7]), np.sin(x[7])
    cp, sp = np.cos(x[8]), np.sin(x[8])
    wb[0] = ct * cp * wn[0] + ct * sp * wn[1] - st * wn[2]
    wb[1] = (sf * st * cp - cf * sp) * wn[0] + (sf * st * sp + cf * cp) * wn[1] + sf * ct * wn[2]
    wb[2] = (cf * st * cp + sf * sp) * wn[0] + (cf * st * sp - sf * cp) * wn[1] + cf * ct * wn[2]


@njit(cache=True, error_model="numpy")
def _derivatives(x, d, P, wn, wb, dx):
    """dx/dt of one aircraft's 12 states for surfaces d = [de, da, dr, dt] in air moving at wn
    (north-east-down; wb: scratch for it in the body frame) (ode.derivatives)."""
    u, v, w = x[3], x[4], x[5]
    phi, theta, psi = x[6], x[7], x[8]
    p, q, r = x[9], x[10], x[11]
    de, da, dr, dt = d[0], d[1], d[2], d[3]

    _ned_to_body(x, wn, wb)
    ur, vr, wr = u - wb[0], v - wb[1], w - wb[2]  # relative to the air (ode.forces_moments)
    Va = np.sqrt(ur**2 + vr**2 + wr**2)
    alpha = np.arctan2(wr, ur)
    beta = np.arcsin(min(max(vr / Va, -1.0), 1.0))
    qbar = 0.5 * P.rho * Va**2 * P.S
    ca, sa = np.cos(alpha), np.sin(alpha)

    em, ep = np.exp(-P.M * (alpha - P.alpha0)), np.exp(P.M * (alpha + P.alpha0))
    sigma = (1 + em + ep) / ((1 + em) * (1 + ep))
    CL_lin = P.C_L_0 + P.C_L_alpha * alpha
    C_L = (1 - sigma) * CL_lin + sigma * 2 * np.sign(alpha) * sa**2 * ca
    C_D = P.C_D_p + CL_lin**2 / (np.pi * P.e * P.AR)
    C_X = -C_D * ca + C_L * sa
    C_X_q = -P.C_D_q * ca + P.C_L_q * sa
    C_X_de = -P.C_D_delta_e * ca + P.C_L_delta_e * sa
    C_Z = -C_D * sa - C_L * ca
    C_Z_q = -P.C_D_q * sa - P.C_L_q * ca
    C_Z_de = -P.C_D_delta_e * sa - P.C_L_delta_e * ca

    c2V, b2V = P.c / (2 * Va), P.b / (2 * Va)
    mg = P.mass * P.g
    fx = (
        -mg * np.sin(theta)
        + qbar * (C_X + C_X_q * c2V * q + C_X_de * de)
        + 0.5 * P.rho * P.S_prop * P.C_prop * ((P.k_motor * dt) ** 2 - Va**2)
    )
    fy = mg * np.cos(theta) * np.sin(phi) + qbar * (
        P.C_Y_0 + P.C_Y_beta * beta + P.C_Y_p * b2V * p + P.C_Y_r * b2V * r + P.C_Y_delta_a * da + P.C_Y_delta_r * dr
    )
    fz = mg * np.cos(theta) * np.cos(phi) + qbar * (C_Z + C_Z_q * c2V * q + C_Z_de * de)
    ell = (
        qbar
        * P.b
        * (
            P.C_ell_0
            + P.C_ell_beta * beta
            + P.C_ell_p * b2V * p
            + P.C_ell_r * b2V * r
            + P.C_ell_delta_a * da
            + P.C_ell_delta_r * dr
        )
        - P.k_Tp * (P.k_Omega * dt) ** 2
    )
    m = qbar * P.c * (P.C_m_0 + P.C_m_alpha * alpha + P.C_m_q * c2V * q + P.C_m_delta_e * de)
    n = (
        qbar
        * P.b
        * (
            P.C_n_0
            + P.C_n_beta * beta
            + P.C_n_p * b2V * p
            + P.C_n_r * b2V * r
            + P.C_n_delta_a * da
            + P.C_n_delta_r * dr
        )
    )

    cphi, sphi = np.cos(phi), np.sin(phi)
    cth, sth, tth = np.cos(theta), np.sin(theta), np.tan(theta)
    cpsi, spsi = np.cos(psi), np.sin(psi)
    dx[0] = cth * cpsi * u + (sphi * sth * cpsi - cphi * spsi) * v + (cphi * sth * cpsi + sphi * spsi) * w
    dx[1] = cth * spsi * u + (sphi * sth * spsi + cphi * cpsi) * v + (cphi * sth * spsi - sphi * cpsi) * w
    dx[2] = sth * u - sphi * cth * v - cphi * cth * w
    dx[3] = r * v - q * w + fx / P.mass
    dx[4] = p * w - r * u + fy / P.mass
    dx[5] = q * u - p * v + fz / P.mass
    dx[6] = p + q * sphi * tth + r * cphi * tth
    dx[7] = q * cphi - r * sphi
    dx[8] = (q * sphi + r * cphi) / cth
    dx[9] = P.G1 * p * q - P.G2 * q * r + P.G3 * ell + P.G4 * n
    dx[10] = P.G5 * p * r - P.G6 * (p**2 - r**2) + m / P.Jy
    dx[11] = P.G7 * p * q - P.G1 * q * r + P.G4 * ell + P.G8 * n


@njit(cache=True, error_model="numpy")
def _rk4(x, d, h, P, wn, k1, k2, k3, k4, tmp, wb):
    """One classical Runge-Kutta step of one aircraft, in place (ode.rk4)."""
    _derivatives(x, d, P, wn, wb, k1)
    for j in range(12):
        tmp[j] = x[j] + 0.5 * h * k1[j]
    _derivatives(tmp, d, P, wn, wb, k2)
    for j in range(12):
        tmp[j] = x[j] + 0.5 * h * k2[j]
    _derivatives(tmp, d, P, wn, wb, k3)
    for j in range(12):
        tmp[j] = x[j] + h * k3[j]
    _derivatives(tmp, d, P, wn, wb, k4)
    for j in range(12):
        x[j] = x[j] + h / 6.0 * (k1[j] + 2 * k2[j] + 2 * k3[j] + k4[j])


@njit(cache=True, error_model="numpy")
def _clip(a, lo, hi):
    return min(max(a, lo), hi)


@njit(cache=True, error_model="numpy")
def _windup(last, inc):
    """The integrator may only move towards the centre while saturated (AttitudeAutopilot._integrate)."""
    if last > 1.0:
        return min(inc, 0.0)
    if last < -1.0:
        return max(inc, 0.0)
    return inc


@njit(cache=True, error_model="numpy")
def _autopilot(x, cmd, h, G, integral, last, out, wn, wb):
    """Surfaces [de, da, dr, dt] of one aircraft in air moving at wn (north-east-down; wb: scratch
    for it in the body frame), its scaler on the airspeed (AttitudeAutopilot.__call__)."""
    phi, theta = x[6], x[7]
    p, q, r = x[9], x[10], x[11]
    _ned_to_body(x, wn, wb)
    V = max(np.sqrt((x[3] - wb[0]) ** 2 + (x[4] - wb[1]) ** 2 + (x[5] - wb[2]) ** 2), G.airspeed_min)
    scaler = G.airspeed_trim / V

    p_sp = _clip((cmd[1] - phi) / G.roll_tc, -G.roll_rmax, G.roll_rmax)
    e = p_sp - p
    integral[0] += _windup(last[0], G.roll_ki * e * h * scaler)
    u = G.roll_kff * scaler * p_sp + G.roll_kp * scaler**2 * e + _clip(integral[0], -G.roll_imax, G.roll_imax)
    last[0] = u
    out[1] = _clip(u, -1.0, 1.0)

    theta_dot_sp = _clip((cmd[0] - theta) / G.pitch_tc, -G.pitch_rmax_neg, G.pitch_rmax_pos)
    cphi = np.cos(phi)
    C = max(abs(cphi), COS_80)
    turn_offset = (-1.0 if cphi < 0.0 else 1.0) * (G.g / V) * (1.0 - C**2) / C
    q_sp = cphi * theta_dot_sp + turn_offset
    e = q_sp - q
    integral[1] += _windup(last[1], G.pitch_ki * e * h * scaler)
    u = G.pitch_kff * scaler * q_sp + G.pitch_kp * scaler**2 * e + _clip(integral[1], -G.pitch_imax, G.pitch_imax)
    last[1] = u
    out[0] = -_clip(u, -1.0, 1.0)

    r_sp = -np.sin(phi) * theta_dot_sp
    e = r_sp - r
    integral[2] += _windup(last[2], G.yaw_ki * e * h)
    u = (G.yaw_kff * r_sp + G.yaw_kp * e + _clip(integral[2], -G.yaw_imax, G.yaw_imax)) * scaler**2
    last[2] = u
    out[2] = -_clip(u, -1.0, 1.0)

    out[3] = _clip(cmd[2], 0.0, 1.0)


@njit(cache=True, error_model="numpy")
def _frame_air(x, steady, gusts, f, wn):
    """wn: the air of frame f, the steady wind plus the frame's body-frame gust in north-east-down
    at the attitude of x (UAVBackend._frame_air); gusts of length 0: steady air."""
    if gusts.shape[0] == 0:
        for j in range(3):
            wn[j] = steady[j]
        return
    cf, sf, ct, st = np.cos(x[6]), np.sin(x[6]), np.cos(x[7]), np.sin(x[7])
    cp, sp = np.cos(x[8]), np.sin(x[8])
    g = gusts[f]
    wn[0] = steady[0] + ct * cp * g[0] + (sf * st * cp - cf * sp) * g[1] + (cf * st * cp + sf * sp) * g[2]
    wn[1] = steady[1] + ct * sp * g[0] + (sf * st * sp + cf * cp) * g[1] + (cf * st * sp - sf * cp) * g[2]
    wn[2] = steady[2] - st * g[0] + sf * ct * g[1] + cf * ct * g[2]


@njit(cache=True, error_model="numpy")
def run_attitude(X, cmd, frames, h, P, G, integral, last, delta, steady, gusts, air):
    """`frames` frames of the attitude loop and RK4 for every aircraft: X (n, 12), cmd (n, 3),
    the autopilot's integral and last unclipped outputs (n, 3) and the surfaces (n, 4), in place;
    in the air of steady (n, 3) and gusts (n, frames or 0, 3), the last frame's air in air (n, 3)."""
    k1, k2, k3, k4, tmp, wb = np.empty(12), np.empty(12), np.empty(12), np.empty(12), np.empty(12), np.empty(3)
    for i in range(X.shape[0]):
        for f in range(frames):
            _frame_air(X[i], steady[i], gusts[i], f, air[i])
            _autopilot(X[i], cmd[i], h, G, integral[i], last[i], delta[i], air[i], wb)
            _rk4(X[i], delta[i], h, P, air[i], k1, k2, k3, k4, tmp, wb)


@njit(cache=True, error_model="numpy")
def run_surfaces(X, delta, frames, h, P, steady, gusts, air):
    """`frames` frames of RK4 with the surfaces delta (n, 4) held, X (n, 12) in place, in air as
    run_attitude's."""
    k1, k2, k3, k4, tmp, wb = np.empty(12), np.empty(12), np.empty(12), np.empty(12), np.empty(12), np.empty(3)
    for i in range(X.shape[0]):
        for f in range(frames):
            _frame_air(X[i], steady[i], gusts[i], f, air[i])
            _rk4(X[i], delta[i], h, P, air[i], k1, k2, k3, k4, tmp, wb)
