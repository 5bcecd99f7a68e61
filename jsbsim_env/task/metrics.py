"""Evaluation metrics of the paper (eqs. 17-19) and the episode outcome, as pure functions.

An episode's samples run over t = 0 .. T (the initial state and every agent step), as the paper's
sums from t = 0 to T.
"""

from __future__ import annotations

import numpy as np


def e_d(pair_dist: np.ndarray, d_form: float) -> np.ndarray:
    """Eq. (17) at one time: mean over the N(N-1)/2 unordered pairs of |d_ij - d_form|; (...,) of
    pair distances (..., n, n)."""
    n = pair_dist.shape[-1]
    if n < 2:
        return np.zeros(pair_dist.shape[:-2])
    # The matrix is symmetric with a zero diagonal: the ordered-pair sum counts each pair twice.
    return (np.abs(pair_dist - d_form).sum(axis=(-2, -1)) - n * abs(d_form)) / (n * (n - 1))


def e_h(h: np.ndarray, h_target: float) -> np.ndarray:
    """Eq. (18) at one time: mean over UAVs of |h_i - h_target|; (...,) of h (..., n)."""
    return np.abs(h - h_target).sum(axis=-1) / h.shape[-1]


def e_v(V: np.ndarray, V_target: float) -> np.ndarray:
    """Eq. (19) at one time: mean over UAVs of |V_i - V_target|; (...,) of V (..., n)."""
    return np.abs(V - V_target).sum(axis=-1) / V.shape[-1]


def success(pos: np.ndarray, target: np.ndarray, distance: float, alive) -> np.ndarray:
    """All UAVs alive at the end and within `distance` of the target point in pn (the target line
    pn = pn_target), pe and h; (...,) of positions (..., n, 3) and alive (...,)."""
    return np.asarray(alive) & (np.abs(pos - target) <= distance).all(axis=(-2, -1))


METRIC_NAMES = ("E_d", "E_h", "E_v", "collision", "obstacle_contact", "crash", "success")
