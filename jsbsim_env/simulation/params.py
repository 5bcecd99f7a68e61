"""The book's aircraft parameters, for the reference ODE model and the trim.

Transcribed from Beard & McLain (2012), Appendix E, independently of the JSBSim file: the
cross-validation compares the two transcriptions, so a typo in either shows up as a difference.
"""

from __future__ import annotations

from dataclasses import dataclass, fields


@dataclass(frozen=True)
class AircraftParams:
    """Physical and aerodynamic parameters, SI units, the book's symbols."""

    mass: float = 13.5
    Jx: float = 0.8244
    Jy: float = 1.135
    Jz: float = 1.759
    Jxz: float = 0.1204
    S: float = 0.55
    b: float = 2.8956
    c: float = 0.18994
    S_prop: float = 0.2027
    rho: float = 1.2682
    e: float = 0.9
    k_motor: float = 80.0
    k_Tp: float = 0.0
    k_Omega: float = 0.0
    C_prop: float = 1.0
    g: float = 9.81
    # Longitudinal
    C_L_0: float = 0.28
    C_L_alpha: float = 3.45
    C_L_q: float = 0.0
    C_L_delta_e: float = -0.36
    C_D_p: float = 0.0437
    C_D_q: float = 0.0
    C_D_delta_e: float = 0.0
    C_m_0: float = -0.02338
    C_m_alpha: float = -0.38
    C_m_q: float = -3.6
    C_m_delta_e: float = -0.5
    M: float = 50.0
    alpha0: float = 0.4712
    # Lateral
    C_Y_0: float = 0.0
    C_Y_beta: float = -0.98
    C_Y_p: float = 0.0
    C_Y_r: float = 0.0
    C_Y_delta_a: float = 0.0
    C_Y_delta_r: float = -0.17
    C_ell_0: float = 0.0
    C_ell_beta: float = -0.12
    C_ell_p: float = -0.26
    C_ell_r: float = 0.14
    C_ell_delta_a: float = 0.08
    C_ell_delta_r: float = 0.105
    C_n_0: float = 0.0
    C_n_beta: float = 0.25
    C_n_p: float = 0.022
    C_n_r: float = -0.35
    C_n_delta_a: float = 0.06
    C_n_delta_r: float = -0.032

    @property
    def AR(self) -> float:
        return self.b**2 / self.S

    @property
    def gammas(self) -> tuple[float, ...]:
        """Gamma, Gamma_1 .. Gamma_8 of the book's rotational equations."""
        Jx, Jy, Jz, Jxz = self.Jx, self.Jy, self.Jz, self.Jxz
        G = Jx * Jz - Jxz**2
        return (
            G,
            Jxz * (Jx - Jy + Jz) / G,
            (Jz * (Jz - Jy) + Jxz**2) / G,
            Jz / G,
            Jxz / G,
            (Jz - Jx) / Jy,
            Jxz / Jy,
            ((Jx - Jy) * Jx + Jxz**2) / G,
            Jx / G,
        )

    def replace(self, **changes) -> AircraftParams:
        known = {f.name for f in fields(self)}
        bad = sorted(set(changes) - known)
        if bad:
            raise ValueError(f"unknown aircraft parameter(s) {bad}; known: {sorted(known)}")
        return AircraftParams(**{**{f.name: getattr(self, f.name) for f in fields(self)}, **changes})


AEROSONDE = AircraftParams()

# Aircraft known to the reference ODE model (the JSBSim backend knows those in aircraft/).
ODE_AIRCRAFT = {"aerosonde": AEROSONDE}
