"""Wings-level, constant-altitude trim (gamma = 0) by a Newton solve on (alpha, delta_e, delta_t).

JSBSim's own trim does not work on a model with custom inputs and no engine, so the same small
solve runs on either backend through UAV.accelerations.
"""

from __future__ import annotations

import numpy as np

from .backend import UAVBackend
from .uav import UAV


def trim_state(airspeed: float, alpha: float, altitude: float = 200.0) -> np.ndarray:
    """The trimmed state for a given alpha: level flight north, theta = alpha."""
    return np.array(
        [0.0, 0.0, altitude, airspeed * np.cos(alpha), 0.0, airspeed * np.sin(alpha), 0.0, alpha, 0.0, 0.0, 0.0, 0.0]
    )


def trim(
    airspeed: float = 25.0,
    backend: str = "jsbsim",
    aircraft: str = "aerosonde",
    altitude: float = 200.0,
    uav: UAVBackend | None = None,
    tol: float = 1e-10,
    max_iter: int = 20,
) -> dict:
    """Trim at `airspeed` (m/s): {"alpha", "theta", "elevator" (rad), "throttle" ([0, 1]), ...}."""
    if not (np.isfinite(airspeed) and 5.0 <= airspeed <= 100.0):
        raise ValueError(f"airspeed must be in [5, 100] m/s, got {airspeed!r}")
    uav = uav or UAV(backend=backend, aircraft=aircraft)

    def residual(z):
        alpha, de, dt = z
        a = uav.accelerations(trim_state(airspeed, alpha, altitude), np.array([de, 0.0, 0.0, dt]))
        return np.array([a[0], a[2], a[4]])  # du/dt, dw/dt, dq/dt

    z = np.array([0.05, -0.05, 0.5])
    for it in range(1, max_iter + 1):  # noqa: B007 - it is read after the loop (the iterations)
        r = residual(z)
        if np.abs(r).max() < tol:
            break
        J = np.empty((3, 3))
        for k in range(3):
            h = np.zeros(3)
            h[k] = 1e-6
            J[:, k] = (residual(z + h) - residual(z - h)) / 2e-6
        z = z - np.linalg.solve(J, r)
    else:
        raise RuntimeError(f"trim at {airspeed} m/s did not converge: residual {r.tolist()}")
    alpha, de, dt = z
    if not 0.0 <= dt <= 1.0:
        raise ValueError(f"no trim at {airspeed} m/s within the throttle range: delta_t = {dt:.3f}")
    return {
        "airspeed": float(airspeed),
        "alpha": float(alpha),
        "theta": float(alpha),
        "elevator": float(de),
        "throttle": float(dt),
        "backend": uav.backend,
        "iterations": it,
        "residual": float(np.abs(r).max()),
    }
