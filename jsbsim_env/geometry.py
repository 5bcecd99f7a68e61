"""Formation geometry shared by the environment and the scripted baseline: the triangular slot
lattice, the assignment of UAVs to slots, and the heading frame in which relative observations are
given."""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import linear_sum_assignment


def lattice_slots(n: int, spacing: float) -> np.ndarray:
    """(n, 2) horizontal slots: the n points of a triangular lattice of `spacing` nearest the origin,
    centred on their mean (n = 2: a pair, 3: an equilateral triangle, 4: a rhombus, 7: a hexagon)."""
    if n == 1:
        return np.zeros((1, 2))
    # lattice points nearest a lattice point or a triangle's centroid, whichever gives more pairs
    # at `spacing` (n = 3: the triangle, not a bent line; n = 7: the hexagon around its centre)
    k = int(math.ceil(math.sqrt(n))) + 2
    pts = np.array([[a + 0.5 * b, b * math.sqrt(3) / 2] for a in range(-k, k + 1) for b in range(-k, k + 1)])
    best = None
    for c0 in (np.zeros(2), np.array([0.5, math.sqrt(3) / 6])):
        d = np.linalg.norm(pts - c0, axis=1)
        order = np.lexsort((np.round(np.arctan2(pts[:, 1] - c0[1], pts[:, 0] - c0[0]), 9), np.round(d, 9)))
        sel = pts[order[:n]]
        pd = np.linalg.norm(sel[:, None] - sel[None], axis=-1)[np.triu_indices(n, 1)]
        cost = np.abs(pd - 1.0).sum()
        if best is None or cost < best[0] - 1e-9:
            best = (cost, sel)
    sel = best[1] * spacing
    return sel - sel.mean(axis=0)


def mission_slots(n: int, d_form: float) -> np.ndarray:
    """(n, 2) slot offsets [pn, pe] about the formation centre, the lattice turned so that a rank of
    UAVs flies abreast at the front (n = 3: two abreast d_form apart, the third behind them), as
    the paper's start boxes place them."""
    s = lattice_slots(n, d_form)
    return np.column_stack([-s[:, 1], s[:, 0]])


def assign_slots(start: np.ndarray, slots: np.ndarray) -> np.ndarray:
    """Slot index of each UAV: the assignment of horizontal start positions (n, 2) to slot positions
    (n, 2) with the least summed squared distance (fixed for the episode)."""
    cost = ((start[:, None, :] - slots[None, :, :]) ** 2).sum(axis=-1)
    rows, cols = linear_sum_assignment(cost)
    out = np.empty(len(start), dtype=int)
    out[rows] = cols
    return out


def heading_frame(d: np.ndarray, psi: np.ndarray) -> np.ndarray:
    """Vectors d (..., n, k, 3) of [north, east, up] turned into each UAV's heading frame
    [forward, right, up] (psi (..., n): the UAV's heading)."""
    c, s = np.cos(psi)[..., None], np.sin(psi)[..., None]
    return np.stack([c * d[..., 0] + s * d[..., 1], -s * d[..., 0] + c * d[..., 1], d[..., 2]], axis=-1)


def inertial_velocity(x: np.ndarray) -> np.ndarray:
    """(..., 3) velocity [north, east, up] of 12-states x (..., 12): the body velocity [u, v, w]
    turned by the Euler angles (Beard & McLain eq. 3.14), down negated."""
    u, v, w = x[..., 3], x[..., 4], x[..., 5]
    cf, sf, ct, st = np.cos(x[..., 6]), np.sin(x[..., 6]), np.cos(x[..., 7]), np.sin(x[..., 7])
    cp, sp = np.cos(x[..., 8]), np.sin(x[..., 8])
    n = ct * cp * u + (sf * st * cp - cf * sp) * v + (cf * st * cp + sf * sp) * w
    e = ct * sp * u + (sf * st * sp + cf * cp) * v + (cf * st * sp - sf * cp) * w
    d = -st * u + sf * ct * v + cf * ct * w
    return np.stack([n, e, -d], axis=-1)


def approach(pos: np.ndarray, vel: np.ndarray, centres: np.ndarray, horizon) -> tuple[np.ndarray, np.ndarray]:
    """Where each UAV's straight-line path over the next `horizon` seconds (now included) comes
    nearest each centre: the time (..., n, m) and the offset (..., n, m, 3) of that point from the
    centre; pos, vel (..., n, 3), centres (..., m, 3), horizon a number or (...,)."""
    r = centres[..., None, :, :] - pos[..., :, None, :]  # (..., n, m, 3)
    vv = np.maximum((vel**2).sum(axis=-1), 1e-9)[..., None]
    horizon = np.asarray(horizon)[..., None, None]
    t = np.minimum(np.maximum((r * vel[..., None, :]).sum(axis=-1) / vv, 0.0), horizon)
    return t, t[..., None] * vel[..., None, :] - r


def closest_approach(pos: np.ndarray, vel: np.ndarray, centres: np.ndarray, horizon) -> np.ndarray:
    """(..., n, m) least distance from each UAV to each centre along its straight-line path over
    the next `horizon` seconds (now included): pos, vel (..., n, 3), centres (..., m, 3)."""
    return np.linalg.norm(approach(pos, vel, centres, horizon)[1], axis=-1)


def body_to_ned(phi, theta, psi, v: np.ndarray) -> np.ndarray:
    """(n, 3) body-frame vectors v rotated into north-east-down (R_b^v, the transpose of R_v^b), for attitudes (n,)."""
    cf, sf, ct, st, cp, sp = np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta), np.cos(psi), np.sin(psi)
    x, y, z = v[:, 0], v[:, 1], v[:, 2]
    return np.column_stack(
        [
            ct * cp * x + (sf * st * cp - cf * sp) * y + (cf * st * cp + sf * sp) * z,
            ct * sp * x + (sf * st * sp + cf * cp) * y + (cf * st * sp - sf * cp) * z,
            -st * x + sf * ct * y + cf * ct * z,
        ]
    )


def ned_to_body(phi, theta, psi, v: np.ndarray) -> np.ndarray:
    """(n, 3) north-east-down vectors v in the body frame (R_v^b)."""
    cf, sf, ct, st, cp, sp = np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta), np.cos(psi), np.sin(psi)
    n_, e, d = v[:, 0], v[:, 1], v[:, 2]
    return np.column_stack(
        [
            ct * cp * n_ + ct * sp * e - st * d,
            (sf * st * cp - cf * sp) * n_ + (sf * st * sp + cf * cp) * e + sf * ct * d,
            (cf * st * cp + sf * sp) * n_ + (cf * st * sp - sf * cp) * e + cf * ct * d,
        ]
    )
