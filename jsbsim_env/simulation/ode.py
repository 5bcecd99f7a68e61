"""Reference model: the book's 12-state equations of motion, RK4, batched over aircraft.

It reads like the book, symbol for symbol (Beard & McLain 2012, eqs. 3.14-3.17, 4.6-4.19), so it
can be checked against the text; JSBSim is cross-validated against it (tools/crossval.py).
"""

from __future__ import annotations

import numpy as np

from ..geometry import ned_to_body
from .params import AircraftParams


def forces_moments(x: np.ndarray, delta: np.ndarray, P: AircraftParams, wind_body=None) -> tuple[np.ndarray, ...]:
    """Body forces (fx, fy, fz) in N and moments (ell, m, n) in N m, each of shape (n,); the air
    moving at wind_body (n, 3) in the body frame (None: calm; section 4.4)."""
    u, v, w = x[:, 3], x[:, 4], x[:, 5]
    if wind_body is not None:  # [u_r, v_r, w_r]: the velocity relative to the air
        u, v, w = u - wind_body[:, 0], v - wind_body[:, 1], w - wind_body[:, 2]
    phi, theta = x[:, 6], x[:, 7]
    p, q, r = x[:, 9], x[:, 10], x[:, 11]
    de, da, dr, dt = delta[:, 0], delta[:, 1], delta[:, 2], delta[:, 3]

    Va = np.sqrt(u**2 + v**2 + w**2)
    alpha = np.arctan2(w, u)
    beta = np.arcsin(np.clip(v / Va, -1.0, 1.0))
    qbar = 0.5 * P.rho * Va**2 * P.S
    ca, sa = np.cos(alpha), np.sin(alpha)

    # Lift and drag with the flat-plate blending of eq. 4.10 and the quadratic drag polar.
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
    return fx, fy, fz, ell, m, n


def derivatives(x: np.ndarray, delta: np.ndarray, P: AircraftParams, wind=None) -> np.ndarray:
    """dx/dt of the 12 states [pn, pe, h, u, v, w, phi, theta, psi, p, q, r], shape (n, 12), in air
    moving at wind (n, 3) north-east-down (None: calm), turned into the body frame at the state's attitude."""
    u, v, w = x[:, 3], x[:, 4], x[:, 5]
    phi, theta, psi = x[:, 6], x[:, 7], x[:, 8]
    p, q, r = x[:, 9], x[:, 10], x[:, 11]
    fx, fy, fz, ell, m, n = forces_moments(x, delta, P, None if wind is None else ned_to_body(phi, theta, psi, wind))
    _, G1, G2, G3, G4, G5, G6, G7, G8 = P.gammas
    cphi, sphi = np.cos(phi), np.sin(phi)
    cth, sth, tth = np.cos(theta), np.sin(theta), np.tan(theta)
    cpsi, spsi = np.cos(psi), np.sin(psi)

    dx = np.empty_like(x)
    dx[:, 0] = cth * cpsi * u + (sphi * sth * cpsi - cphi * spsi) * v + (cphi * sth * cpsi + sphi * spsi) * w
    dx[:, 1] = cth * spsi * u + (sphi * sth * spsi + cphi * cpsi) * v + (cphi * sth * spsi - sphi * cpsi) * w
    dx[:, 2] = sth * u - sphi * cth * v - cphi * cth * w
    dx[:, 3] = r * v - q * w + fx / P.mass
    dx[:, 4] = p * w - r * u + fy / P.mass
    dx[:, 5] = q * u - p * v + fz / P.mass
    dx[:, 6] = p + q * sphi * tth + r * cphi * tth
    dx[:, 7] = q * cphi - r * sphi
    dx[:, 8] = (q * sphi + r * cphi) / cth
    dx[:, 9] = G1 * p * q - G2 * q * r + G3 * ell + G4 * n
    dx[:, 10] = G5 * p * r - G6 * (p**2 - r**2) + m / P.Jy
    dx[:, 11] = G7 * p * q - G1 * q * r + G4 * ell + G8 * n
    return dx


def rk4(x: np.ndarray, delta: np.ndarray, dt: float, P: AircraftParams, wind=None) -> np.ndarray:
    """One classical Runge-Kutta step with the inputs and the wind (north-east-down) held over it."""
    k1 = derivatives(x, delta, P, wind)
    k2 = derivatives(x + 0.5 * dt * k1, delta, P, wind)
    k3 = derivatives(x + 0.5 * dt * k2, delta, P, wind)
    k4 = derivatives(x + dt * k3, delta, P, wind)
    return x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
