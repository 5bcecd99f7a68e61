"""The UAV factory: ``UAV(backend=...)`` builds the named backend (jsbsim_backend, ode_backend); the
backends' interface (UAVBackend), names, limits and SimulationDiverged are re-exported from
jsbsim_env.simulation.backend, which the backends import, so the dependency is one-way: factory ->
backends -> interface. A backend's module is imported when it is first built (jsbsim, numba)."""

from __future__ import annotations

from .autopilot import AutopilotGains
from .backend import (
    COMMAND_HIGH,
    COMMAND_LOW,
    COMMAND_NAMES,
    ENVELOPE,
    STATE_NAMES,
    SURFACE_HIGH,
    SURFACE_LOW,
    SURFACE_NAMES,
    SimulationDiverged,
    UAVBackend,
    envelope_violation,
    wrap_angle,
)

__all__ = [
    "COMMAND_HIGH",
    "COMMAND_LOW",
    "COMMAND_NAMES",
    "ENVELOPE",
    "STATE_NAMES",
    "SURFACE_HIGH",
    "SURFACE_LOW",
    "SURFACE_NAMES",
    "UAV",
    "SimulationDiverged",
    "UAVBackend",
    "envelope_violation",
    "wrap_angle",
]


def UAV(
    backend: str = "jsbsim",
    aircraft: str = "aerosonde",
    sim_hz: float = 120.0,
    batch: int | None = None,
    gains: AutopilotGains | dict | None = None,
) -> UAVBackend:
    """Build a UAV simulation on the named backend ("jsbsim", "ode", or "ode_numba": the ODE model
    compiled)."""
    if backend == "jsbsim":
        from .jsbsim_backend import JSBSimUAV

        return JSBSimUAV(aircraft, sim_hz, batch, gains)
    if backend == "ode":
        from .ode_backend import OdeUAV

        return OdeUAV(aircraft, sim_hz, batch, gains)
    if backend == "ode_numba":
        from .ode_backend import CompiledOdeUAV

        return CompiledOdeUAV(aircraft, sim_hz, batch, gains)
    raise ValueError(f"unknown backend {backend!r}; available: 'jsbsim', 'ode', 'ode_numba'")
