"""Attitude step responses through the autopilot, with the control metrics fixed-wing papers report."""

from __future__ import annotations

import math

import numpy as np

from ..simulation.trim import trim, trim_state
from ..simulation.uav import UAV, SimulationDiverged

STEPS = {"pitch": (0, 0.2), "roll": (1, 0.4)}  # command index, step size (rad)


def step_metrics(
    t: np.ndarray, y: np.ndarray, y0: float, target: float, band: float = 0.05, steady_window: float = 2.0
) -> dict:
    """Rise time (10-90 % of the step), overshoot (% of the step beyond the target), settling time
    (last time outside +-`band` of the step around the final value) and steady error (target minus
    the mean of the last `steady_window` seconds)."""
    step = target - y0
    frac = (y - y0) / step
    rise = math.inf
    if (frac >= 0.9).any():
        rise = float(t[np.argmax(frac >= 0.9)] - t[np.argmax(frac >= 0.1)])
    final = y[t >= t[-1] - steady_window].mean()
    outside = np.nonzero(np.abs(y - final) > band * abs(step))[0]
    settle = (
        float(t[outside[-1] + 1])
        if outside.size and outside[-1] + 1 < len(t)
        else (0.0 if not outside.size else math.inf)
    )
    return {
        "rise_time_s": rise,
        "overshoot_pct": float(max(0.0, (frac.max() - 1.0) * 100.0)),
        "settling_time_s": settle,
        "steady_error_rad": float(target - final),
    }


def attitude_step(
    axis: str,
    backend: str,
    airspeed: float = 40.0,
    seconds: float = 20.0,
    sample: float = 1.0 / 120.0,
    sim_hz: float = 120.0,
) -> dict:
    """Fly a step of STEPS[axis] from trim; returns the time series and the metrics."""
    k, size = STEPS[axis]
    tr = trim(airspeed, backend="ode")
    x0 = trim_state(airspeed, tr["alpha"])
    cmd = np.array([tr["theta"], 0.0, tr["throttle"]])
    y0 = x0[7] if axis == "pitch" else x0[6]
    cmd[k] += size
    uav = UAV(backend=backend, sim_hz=sim_hz)
    xs = [uav.reset(x0)]
    diverged = None
    try:
        for _ in range(round(seconds / sample)):
            xs.append(uav.step_attitude(cmd, seconds=sample))
    except SimulationDiverged as exc:
        diverged = exc.reason
    x = np.array(xs)
    t = sample * np.arange(len(x))
    y = x[:, 7] if axis == "pitch" else x[:, 6]
    metrics = step_metrics(t, y, y0, cmd[k])
    Va = np.linalg.norm(x[:, 3:6], axis=1)
    alpha = np.arctan2(x[:, 5], x[:, 3])
    # Controlled flight: no divergence, airspeed kept above the scaler floor, alpha below stall.
    metrics["controlled_flight"] = bool(diverged is None and Va.min() > 15.0 and np.abs(alpha).max() < 0.4712)
    metrics["min_airspeed_mps"] = float(Va.min())
    metrics["max_alpha_deg"] = float(np.degrees(np.abs(alpha).max()))
    if diverged:
        metrics["diverged"] = diverged
    return {"t": t, "x": x, "command": cmd, "metrics": metrics}
