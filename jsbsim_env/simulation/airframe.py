"""Airframe uncertainty: each UAV's parameters scaled per episode (a scenario's ``randomize:`` section).

A factor s on a parameter multiplies the book's value; ``inertia`` scales Jx, Jy, Jz and Jxz
together. Both backends fly the same factors: the ODE model through its AircraftParams, JSBSim
through properties of the aircraft file (aircraft/aerosonde: the point mass at the CG for the mass,
``randomize/*`` for the rest), set from Python after each reset, never by rewriting the XML.
"""

from __future__ import annotations

import numpy as np

from .params import AircraftParams

SCALED = ("mass", "inertia", "C_L_alpha", "C_D_p", "C_m_alpha", "C_m_q", "k_motor")
INERTIA = ("Jx", "Jy", "Jz", "Jxz")


def scaled_params(P: AircraftParams, scales: np.ndarray) -> AircraftParams:
    """P with the factors applied: scales (len(SCALED),) gives scalar fields, (n, len(SCALED)) gives
    (n,) arrays, one value per aircraft, which the numpy model broadcasts."""
    s = dict(zip(SCALED, np.asarray(scales, dtype=float).T, strict=True))
    J = s.pop("inertia")
    return P.replace(**{k: getattr(P, k) * v for k, v in s.items()}, **{k: getattr(P, k) * J for k in INERTIA})


class Airframes:
    """A scenario's ``randomize:`` section (scenario.RandomizeConfig) as each episode's factors."""

    def __init__(self, cfg):
        self.bounds = np.array([getattr(cfg, k) for k in SCALED], dtype=float)
        self.off = not self.bounds.any()

    def draw(self, rng: np.random.Generator, n: int) -> np.ndarray | None:
        """An episode's factors for n aircraft from rng, (n, len(SCALED)), each uniform in
        [1 - r, 1 + r] for its bound r (1 where r is 0); None, and nothing drawn, when every bound
        is 0: the book's airframe."""
        if self.off:
            return None
        return 1.0 + self.bounds * rng.uniform(-1.0, 1.0, (n, len(SCALED)))

    def reset(self, uav, rng: np.random.Generator) -> np.ndarray | None:
        """Draw an episode's factors for every aircraft of `uav` and give them to it, which must not
        have stepped since its reset; None when off (``draw``)."""
        s = self.draw(rng, uav.n)
        if s is not None:
            uav.set_airframe(s if uav.batched else s[0])
        return s
