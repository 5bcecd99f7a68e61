"""The air the UAVs fly in: a steady wind and Dryden gusts (Beard & McLain 2012, section 4.4).

The wind at an aircraft is the steady part (north, east, down, m/s: the air mass's velocity) plus a
gust in its body frame; the aerodynamics see the velocity relative to it.
Gusts come from the Dryden transfer functions driven by unit white noise, at the
nominal airspeed V_a0 (the scenario's V_target, so that the sequence does not depend on the
flight), sampled exactly at the simulation rate (a zero-order-hold discretisation of the
continuous filters and their noise, Van Loan 1978) and started in their stationary distribution:
each component has the model's standard deviation from the first frame on. Both backends are given
the same sequence (``UAVBackend.set_wind``).

Table 4.1's parameters, and "severe" from MIL-F-8785C, whose low-altitude intensities scale with
the wind at 20 ft (light 15, moderate 30, severe 45 kt): three times Beard's light values.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from ..geometry import ned_to_body

# (L_u = L_v, L_w) in m and (sigma_u = sigma_v, sigma_w) in m/s, per altitude band and intensity.
LENGTHS = {"low": (200.0, 50.0), "medium": (533.0, 533.0)}  # Table 4.1: 50 m and 600 m
SIGMAS = {
    "low": {"light": (1.06, 0.7), "moderate": (2.12, 1.4), "severe": (3.18, 2.1)},
    "medium": {"light": (1.5, 1.5), "moderate": (3.0, 3.0), "severe": (4.5, 4.5)},
}


def _filter(sigma: float, length: float, Va: float, order: int):
    """(A, B, C) of a Dryden filter in state-space form: order 1 for u, 2 for v and w."""
    a = Va / length
    if order == 1:  # sigma sqrt(2 Va / L) / (s + Va / L)
        return np.array([[-a]]), np.array([[1.0]]), np.array([[sigma * np.sqrt(2 * a)]])
    # sigma sqrt(3 Va / L) (s + Va / (sqrt(3) L)) / (s + Va / L)^2
    K = sigma * np.sqrt(3 * a)
    A = np.array([[0.0, 1.0], [-(a**2), -2 * a]])
    return A, np.array([[0.0], [1.0]]), np.array([[K * a / np.sqrt(3.0), K]])


def _discretise(A, B, dt):
    """The exact sampled system: x[k+1] = Phi x[k] + w[k], w ~ N(0, Qd), for unit white noise."""
    n = A.shape[0]
    F = scipy.linalg.expm(np.block([[-A, B @ B.T], [np.zeros((n, n)), A.T]]) * dt)
    Phi = F[n:, n:].T
    Qd = Phi @ F[:n, n:]
    return Phi, (Qd + Qd.T) / 2


class DrydenGusts:
    """The gust sequences of one scenario: ``sample(rng, n, frames)`` (n, frames, 3) body-frame
    [u_wg, v_wg, w_wg] in m/s, one frame every dt seconds."""

    def __init__(self, intensity: str, altitude: str, Va: float, dt: float):
        (L_uv, L_w), (s_uv, s_w) = LENGTHS[altitude], SIGMAS[altitude][intensity]
        self.sigmas = np.array([s_uv, s_uv, s_w])
        parts = [_filter(s_uv, L_uv, Va, 1), _filter(s_uv, L_uv, Va, 2), _filter(s_w, L_w, Va, 2)]
        # the three filters as one block-diagonal system of 5 states, y = C x
        A = scipy.linalg.block_diag(*(a for a, _, _ in parts))
        B = scipy.linalg.block_diag(*(b for _, b, _ in parts))
        self.C = scipy.linalg.block_diag(*(c for _, _, c in parts))  # (3, 5)
        self.Phi, Qd = _discretise(A, B, dt)
        P = scipy.linalg.solve_discrete_lyapunov(self.Phi, Qd)  # the stationary covariance
        self.L_noise, self.L_start = np.linalg.cholesky(Qd), np.linalg.cholesky(P)
        self.stationary_cov = P

    def sample(self, rng: np.random.Generator, n: int, frames: int) -> np.ndarray:
        x = rng.standard_normal((n, 5)) @ self.L_start.T
        noise = rng.standard_normal((frames, n, 5)) @ self.L_noise.T
        states = np.empty((frames, n, 5))
        PhiT = self.Phi.T
        for f in range(frames):
            states[f] = x
            x = x @ PhiT + noise[f]
        return (states @ self.C.T).transpose(1, 0, 2)


class Air:
    """A scenario's ``wind:`` section (scenario.WindConfig) as the air of each episode."""

    def __init__(self, cfg, V_a0: float, dt: float):
        self.calm = cfg.calm
        self.steady = np.asarray(cfg.steady, dtype=float)
        self.gusts = None if cfg.gusts == "none" else DrydenGusts(cfg.gusts, cfg.gust_altitude, V_a0, dt)

    def draw(self, rng: np.random.Generator, n: int, frames: int) -> np.ndarray | None:
        """An episode's gusts for n aircraft, (n, frames, 3), from rng; None (nothing drawn) without gusts."""
        return None if self.calm or self.gusts is None else self.gusts.sample(rng, n, frames)

    def reset(self, uav, x0: np.ndarray, gusts: np.ndarray | None, rows=None) -> np.ndarray:
        """Reset the aircraft `rows` of `uav` (None: all) at x0 in this air with their gusts (from
        ``draw``), and return the whole state. The velocities of x0 are taken relative to the air
        (the steady wind is added to them): the same start, carried by the air mass. In calm air
        nothing is changed, so a calm episode is what it was before wind existed."""
        if self.calm:
            return uav.reset(x0, rows)
        x = np.array(x0, dtype=float, copy=True)
        xb = x.reshape(-1, 12)
        steady = np.tile(self.steady, (len(xb), 1))
        xb[:, 3:6] += ned_to_body(xb[:, 6], xb[:, 7], xb[:, 8], steady)
        if uav.batched:
            uav.set_wind(steady, gusts, rows)
        else:
            uav.set_wind(self.steady, None if gusts is None else gusts[0])
        return uav.reset(x, rows)
