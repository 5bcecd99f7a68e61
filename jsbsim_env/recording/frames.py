"""Frames of the rerun world: NED positions and FRD attitudes as ENU positions and FLU quaternions.

rerun draws a right-handed z-up world (x east, y north, z up) and bodies with x forward, y left,
z up; the simulation is NED with FRD bodies. Quaternions are (x, y, z, w), rerun's order.
"""

from __future__ import annotations

import numpy as np

# World NED -> ENU: x_enu = y_ned (east), y_enu = x_ned (north), z_enu = -z_ned: a rotation by pi
# about (1, 1, 0)/sqrt(2). Body FLU -> FRD: a rotation by pi about x.
_Q_NED_TO_ENU = np.array([np.sqrt(0.5), np.sqrt(0.5), 0.0, 0.0])
_Q_FLU_TO_FRD = np.array([1.0, 0.0, 0.0, 0.0])


def _qmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product of (..., 4) xyzw quaternions."""
    ax, ay, az, aw = np.moveaxis(a, -1, 0)
    bx, by, bz, bw = np.moveaxis(b, -1, 0)
    return np.stack(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ],
        axis=-1,
    )


def quat_ned_frd(phi, theta, psi) -> np.ndarray:
    """xyzw quaternion of the body-FRD-to-NED rotation for ZYX Euler angles (psi, theta, phi)."""
    cr, sr = np.cos(np.asarray(phi) / 2), np.sin(np.asarray(phi) / 2)
    cp, sp = np.cos(np.asarray(theta) / 2), np.sin(np.asarray(theta) / 2)
    cy, sy = np.cos(np.asarray(psi) / 2), np.sin(np.asarray(psi) / 2)
    return np.stack(
        [
            sr * cp * cy - cr * sp * sy,
            cr * sp * cy + sr * cp * sy,
            cr * cp * sy - sr * sp * cy,
            cr * cp * cy + sr * sp * sy,
        ],
        axis=-1,
    )


# q -> q(NED->ENU) * q * q(FLU->FRD) is linear in q: this matrix (applied as q @ _Q_MAP).
_Q_MAP = _qmul(_qmul(_Q_NED_TO_ENU[None], np.eye(4)), _Q_FLU_TO_FRD[None])


def quat_enu_flu(phi, theta, psi) -> np.ndarray:
    """xyzw quaternion rotating body FLU vectors (x forward, y left, z up) into the ENU world,
    from the NED/FRD Euler angles: q = q(NED->ENU) * q(FRD->NED) * q(FLU->FRD)."""
    return quat_ned_frd(phi, theta, psi) @ _Q_MAP


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """(..., 3, 3) rotation matrices of (..., 4) xyzw unit quaternions."""
    x, y, z, w = np.moveaxis(np.asarray(q, float), -1, 0)
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
            np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
        ],
        -2,
    )


def ned_to_enu(pos: np.ndarray) -> np.ndarray:
    """[pn, pe, h] (..., 3) -> [east, north, up]."""
    pos = np.asarray(pos, float)
    return np.stack([pos[..., 1], pos[..., 0], pos[..., 2]], axis=-1)
