"""The paper's reward terms as small pure functions of arrays (eqs. 10-16).

Positions are (n, 3) arrays of [pn, pe, h]; speeds (n,); obstacle distances (n, m) to the
obstacles' surfaces (centre distance minus radius, so 0 is contact).
"""
from __future__ import annotations

import numpy as np


def r_navig(pos: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Eq. (10)/(12): |pn - pn_t| + |pe - pe_t|."""
    return np.abs(pos[:, 0] - target[0]) + np.abs(pos[:, 1] - target[1])


def single_attitude(pos, V, target, V_target, eta_h, eta_v) -> np.ndarray:
    """Eq. (13), method 2 (attitude loop): -r_navig - eta_h |h - h_t| - eta_v |V - V_t|."""
    return -r_navig(pos, target) - eta_h * np.abs(pos[:, 2] - target[2]) - eta_v * np.abs(V - V_target)


def single_surface(x: np.ndarray, target, V_target, eta_v) -> np.ndarray:
    """Eq. (11), method 1 (direct control), from 12-states x (n, 12)."""
    V = np.linalg.norm(x[:, 3:6], axis=1)
    return (-r_navig(x[:, 0:3], target) - np.abs(x[:, 2] - target[2]) - eta_v * np.abs(V - V_target)
            - np.abs(x[:, 6:12]).sum(axis=1))


def pair_distances(pos: np.ndarray) -> np.ndarray:
    """(n, n) distances between UAVs."""
    d = pos[:, None, :] - pos[None, :, :]
    return np.sqrt((d**2).sum(axis=-1))


def formation(pair_dist: np.ndarray, d_form: float) -> float:
    """Eq. (14), read as -sum over ordered pairs i != j of |d_ij - d_form| (the same for every UAV)."""
    n = pair_dist.shape[0]
    off = ~np.eye(n, dtype=bool)
    return -float(np.abs(pair_dist[off] - d_form).sum())


def obstacle_distances(pos: np.ndarray, centres: np.ndarray, radius: float) -> np.ndarray:
    """(n, m) distances from UAVs to obstacle surfaces."""
    if centres.shape[0] == 0:
        return np.zeros((pos.shape[0], 0))
    d = pos[:, None, :] - centres[None, :, :]
    return np.sqrt((d**2).sum(axis=-1)) - radius


def obstacle(dist: np.ndarray, d_form: float, d_detection: float, contact_penalty: float) -> np.ndarray:
    """Eq. (15) per UAV and obstacle: 0 beyond d_detection, -d_form / dist inside it, the contact
    penalty at contact (dist <= 0)."""
    with np.errstate(divide="ignore"):
        inside = -d_form / np.where(dist > 0, dist, 1.0)
    return np.where(dist <= 0, contact_penalty, np.where(dist > d_detection, 0.0, inside))


def total(R_single, R_form, R_obs_sum, K, alpha_s, alpha_f, alpha_o) -> np.ndarray:
    """Eq. (16): (1/K)[alpha_s R_single + alpha_f R_form + alpha_o sum_k R_obs^k]."""
    return (alpha_s * R_single + alpha_f * R_form + alpha_o * R_obs_sum) / K


def schedule_point(start: np.ndarray, target: np.ndarray, V_target: float, t: float) -> np.ndarray:
    """The reference point of the tracking variant: it leaves `start` (n, 3) at t = 0 towards the
    target at V_target along pn and stops on the target line pn = pn_target."""
    ref = np.array(start, dtype=float, copy=True)
    ref[:, 0] = np.minimum(start[:, 0] + V_target * t, target[0])
    ref[:, 1] = target[1]
    ref[:, 2] = target[2]
    return ref
