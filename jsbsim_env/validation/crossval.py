"""Cross-validation of JSBSim against the reference ODE model, from identical states and inputs.

Each case is a start state plus a sequence of inputs; both backends fly it and the differences of
their trajectories, sampled every 0.1 s, are reported as max and RMS of position (m), body
velocity (m/s), Euler angles (deg) and body rates (deg/s). ``in_air`` flies the same cases in a
steady crosswind or in Dryden gusts (the same sequence on both backends), from states that move
with the air mass.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..geometry import ned_to_body
from ..simulation.trim import trim, trim_state
from ..simulation.uav import UAV, SimulationDiverged, wrap_angle
from ..simulation.wind import DrydenGusts

SAMPLE = 0.1  # s between samples (and open-loop input changes)
AGENT_STEP = 0.5  # s between attitude-command changes
# (position m, angles deg) limits on the max difference; the random episodes use the median over
# episodes of each episode's max.
THRESHOLDS = {"open_loop": (0.05, 0.2), "closed_loop": (0.5, 0.5), "random": (2.0, 1.0)}
# Thresholds known to be missed, with the bound within which the miss is the known one (reported,
# not failed) and why. The random episodes' median position difference is first order in the frame
# time: 2.09 m at 120 Hz, 1.13 m at 240 Hz (docs/aircraft.md, "Cross-validation"); beyond the bound it fails.
# In gusts the wind changes every frame, and JSBSim integrates each frame with the derivatives of
# the frame before: the same first-order departure, on every case (open loop, gust seeds 0 and 1:
# 0.15 and 0.44 m, 0.22 and 0.35 deg at 120 Hz; 0.11 and 0.06 m, 0.14 and 0.09 deg at 240 Hz).
_MULTISTEP = "JSBSim's multistep integrators depart O(dt) from the zero-order hold of the RK4 reference"
KNOWN_MISSES = {
    ("random", "position_m"): (2.5, f"{_MULTISTEP}; halves at 240 Hz"),
    ("gusts", "open_loop", "position_m"): (0.5, f"{_MULTISTEP}, the wind changing every frame"),
    ("gusts", "open_loop", "angle_deg"): (0.4, f"{_MULTISTEP}, the wind changing every frame"),
    ("gusts", "random", "position_m"): (3.5, f"{_MULTISTEP}, the wind changing every frame"),
}


def known_miss(air: str, kind: str, metric: str):
    """(bound, why) of a known miss in `air`, or None; the calm air's hold in every air."""
    return KNOWN_MISSES.get((air, kind, metric)) or KNOWN_MISSES.get((kind, metric))


# The paper's initial-state distribution of a UAV (section 7.2, UAV 1's box).
INITIAL_LOW = np.array([0.0, 0.0, 160.0, 10.0, 1.0, 1.0, -0.5, -0.5, -0.5, -0.5, -0.5, -0.5])
INITIAL_HIGH = np.array([100.0, 100.0, 240.0, 40.0, 5.0, 5.0, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5])


@dataclass
class Case:
    name: str
    kind: str  # open_loop | closed_loop | random
    x0: np.ndarray
    mode: str  # surfaces | attitude
    inputs: np.ndarray  # one row per SAMPLE interval
    description: str = ""
    wind: np.ndarray | None = None  # steady north-east-down air mass (m/s); None: calm
    gusts: np.ndarray | None = None  # (frames, 3) body-frame gusts at the simulation rate


@dataclass
class Result:
    case: Case
    t: np.ndarray
    x: dict = field(default_factory=dict)  # backend -> (samples, 12)
    diverged: dict = field(default_factory=dict)  # backend -> reason

    def differences(self) -> dict:
        a, b = self.x["jsbsim"], self.x["ode"]
        n = min(len(a), len(b))
        a, b = a[:n], b[:n]
        pos = np.linalg.norm(a[:, 0:3] - b[:, 0:3], axis=1)
        vel = np.linalg.norm(a[:, 3:6] - b[:, 3:6], axis=1)
        ang = np.degrees(np.abs(wrap_angle(a[:, 6:9] - b[:, 6:9]))).max(axis=1)
        rate = np.degrees(np.abs(a[:, 9:12] - b[:, 9:12])).max(axis=1)
        out = {}
        for key, d in (("position_m", pos), ("velocity_mps", vel), ("angle_deg", ang), ("rate_dps", rate)):
            out[f"{key}_max"] = float(d.max())
            out[f"{key}_rms"] = float(np.sqrt(np.mean(d**2)))
        return out


def _repeat(rows: list, seconds: float) -> np.ndarray:
    return np.repeat(np.array(rows, dtype=float), round(seconds / SAMPLE), axis=0)


def _doublet(base: np.ndarray, k: int, amplitude: float, t_total=10.0) -> np.ndarray:
    """base held, +amplitude on input k for 1-2 s, -amplitude for 2-3 s."""
    u = _repeat([base], t_total)
    u[10:20, k] += amplitude
    u[20:30, k] -= amplitude
    return u


def open_loop_cases() -> list[Case]:
    cases = []
    for V in (25.0, 40.0):
        tr = trim(V, backend="ode")
        base = np.array([tr["elevator"], 0.0, 0.0, tr["throttle"]])
        cases.append(
            Case(
                f"trim_hold_{V:.0f}",
                "open_loop",
                trim_state(V, tr["alpha"]),
                "surfaces",
                _repeat([base], 10.0),
                f"trim at {V:.0f} m/s held for 10 s",
            )
        )
    tr = trim(25.0, backend="ode")
    x0 = trim_state(25.0, tr["alpha"])
    base = np.array([tr["elevator"], 0.0, 0.0, tr["throttle"]])
    for name, k in (("elevator", 0), ("aileron", 1), ("rudder", 2)):
        cases.append(
            Case(
                f"{name}_doublet",
                "open_loop",
                x0,
                "surfaces",
                _doublet(base, k, 0.05),
                f"{name} doublet +-0.05 rad at 1-3 s from trim at 25 m/s",
            )
        )
    u = _repeat([base], 10.0)
    # +0.05 is already +30 N of thrust (0.22 g): the simple propeller is strong.
    u[10:, 3] += 0.05
    cases.append(Case("throttle_step", "open_loop", x0, "surfaces", u, "throttle +0.05 at 1 s from trim at 25 m/s"))
    return cases


def closed_loop_cases(t_total: float = 20.0) -> list[Case]:
    tr = trim(40.0, backend="ode")
    x0 = trim_state(40.0, tr["alpha"])
    th, dt = tr["theta"], tr["throttle"]
    steps = {"pitch_step": [th + 0.2, 0.0, dt], "roll_step": [th, 0.4, dt], "combined_step": [th + 0.2, 0.4, dt]}
    return [
        Case(
            name,
            "closed_loop",
            x0,
            "attitude",
            _repeat([cmd], t_total),
            f"attitude command {np.round(cmd, 3).tolist()} from trim at 40 m/s",
        )
        for name, cmd in steps.items()
    ]


def random_cases(episodes: int = 20, seed: int = 0, t_total: float = 25.0) -> list[Case]:
    """The paper's initial states with uniform random commands in its action space every 0.5 s."""
    rng = np.random.default_rng(seed)
    cases = []
    per_cmd = round(AGENT_STEP / SAMPLE)
    for k in range(episodes):
        x0 = rng.uniform(INITIAL_LOW, INITIAL_HIGH)
        cmds = rng.uniform([-0.5, -0.5, 0.0], [0.5, 0.5, 1.0], (round(t_total / AGENT_STEP), 3))
        cases.append(
            Case(
                f"random_{k:02d}",
                "random",
                x0,
                "attitude",
                np.repeat(cmds, per_cmd, axis=0),
                f"paper initial state, random commands, seed {seed} episode {k}",
            )
        )
    return cases


AIRS = {"calm": "no wind", "crosswind": "a steady 10 m/s wind from the west", "gusts": "moderate Dryden gusts"}


def in_air(cases: list[Case], air: str, seed: int = 0, sim_hz: float = 120.0) -> list[Case]:
    """The cases in one of AIRS, each started moving with the air mass (its airspeed and attitude
    unchanged); the gusts low-altitude moderate at a nominal 40 m/s, one sequence per case from seed."""
    if air not in AIRS:
        raise ValueError(f"unknown air {air!r}; one of {sorted(AIRS)}")
    if air == "calm":
        return cases
    rng = np.random.default_rng(seed)
    gusts = DrydenGusts("moderate", "low", 40.0, 1.0 / sim_hz) if air == "gusts" else None
    out = []
    for c in cases:
        wind = np.array([0.0, 10.0, 0.0]) if air == "crosswind" else np.zeros(3)
        x0 = c.x0.copy()
        x0[3:6] += ned_to_body(x0[None, 6], x0[None, 7], x0[None, 8], wind[None])[0]
        frames = round(len(c.inputs) * SAMPLE * sim_hz)
        seq = None if gusts is None else gusts.sample(rng, 1, frames)[0]
        out.append(Case(c.name, c.kind, x0, c.mode, c.inputs, f"{c.description}, in {AIRS[air]}", wind=wind, gusts=seq))
    return out


def fly(case: Case, backend: str, sim_hz: float = 120.0) -> tuple[np.ndarray, str | None]:
    uav = UAV(backend=backend, sim_hz=sim_hz)
    if case.wind is not None or case.gusts is not None:
        uav.set_wind(case.wind, case.gusts)
    xs = [uav.reset(case.x0)]
    step = uav.step_surfaces if case.mode == "surfaces" else uav.step_attitude
    try:
        for u in case.inputs:
            xs.append(step(u, seconds=SAMPLE))
    except SimulationDiverged as exc:
        return np.array(xs), exc.reason
    return np.array(xs), None


def run_case(case: Case, sim_hz: float = 120.0) -> Result:
    res = Result(case, SAMPLE * np.arange(len(case.inputs) + 1))
    for backend in ("jsbsim", "ode"):
        res.x[backend], why = fly(case, backend, sim_hz)
        if why:
            res.diverged[backend] = why
    return res


def summarise(results: list[Result], air: str = "calm") -> dict:
    """Per-case differences and pass/fail against THRESHOLDS, and the overall verdict: passed unless
    a group misses a threshold other than a known miss (KNOWN_MISSES, in `air`) within its bound."""
    report = {
        "thresholds": {k: {"position_m": p, "angle_deg": a} for k, (p, a) in THRESHOLDS.items()},
        "cases": {},
        "groups": {},
    }
    for r in results:
        row = {"kind": r.case.kind, "description": r.case.description, **r.differences()}
        if r.diverged:
            row["diverged"] = r.diverged
        report["cases"][r.case.name] = row
    for kind, (pos_lim, ang_lim) in THRESHOLDS.items():
        rows = [v for v in report["cases"].values() if v["kind"] == kind]
        if not rows:
            continue
        pos = np.array([v["position_m_max"] for v in rows])
        ang = np.array([v["angle_deg_max"] for v in rows])
        diverged = sum("diverged" in v for v in rows)
        stat = np.median if kind == "random" else np.max
        group = {
            "statistic": "median of per-case max" if kind == "random" else "max over cases",
            "position_m": float(stat(pos)),
            "angle_deg": float(stat(ang)),
            "worst_position_m": float(pos.max()),
            "worst_angle_deg": float(ang.max()),
            "cases": len(rows),
            "diverged": diverged,
        }
        group["passed"] = bool(group["position_m"] <= pos_lim and group["angle_deg"] <= ang_lim and diverged == 0)
        limits = {"position_m": pos_lim, "angle_deg": ang_lim}
        missed = [k for k, lim in limits.items() if group[k] > lim]
        known = [k for k in missed if group[k] <= (known_miss(air, kind, k) or (-np.inf,))[0]]
        group["known_miss"] = None  # a text when every miss of the group is a known one, within its bound
        if missed and known == missed and not diverged:
            group["known_miss"] = "; ".join(
                f"{k} {group[k]:.4g} > {limits[k]} (known up to {known_miss(air, kind, k)[0]}: "
                f"{known_miss(air, kind, k)[1]})"
                for k in known
            )
        report["groups"][kind] = group
    report["known_misses"] = sum(g["known_miss"] is not None for g in report["groups"].values())
    report["passed"] = all(g["passed"] or g["known_miss"] for g in report["groups"].values())
    return report


def all_cases(random_episodes: int = 20, seed: int = 0) -> list[Case]:
    return open_loop_cases() + closed_loop_cases() + random_cases(random_episodes, seed)


def format_report(report: dict) -> str:
    lines = [
        f"{'case':18s} {'pos max':>8s} {'pos rms':>8s} {'vel max':>8s} "
        f"{'ang max':>8s} {'ang rms':>8s} {'rate max':>8s}",
        f"{'':18s} {'m':>8s} {'m':>8s} {'m/s':>8s} {'deg':>8s} {'deg':>8s} {'deg/s':>8s}",
    ]
    for name, v in report["cases"].items():
        flag = "  DIVERGED " + str(v["diverged"]) if "diverged" in v else ""
        lines.append(
            f"{name:18s} {v['position_m_max']:8.4f} {v['position_m_rms']:8.4f} {v['velocity_mps_max']:8.4f} "
            f"{v['angle_deg_max']:8.4f} {v['angle_deg_rms']:8.4f} {v['rate_dps_max']:8.4f}{flag}"
        )
    lines.append("")
    for kind, g in report["groups"].items():
        lim = THRESHOLDS[kind]
        lines.append(
            f"{kind:12s} {g['statistic']:24s} position {g['position_m']:.4f} m (<= {lim[0]}), "
            f"angle {g['angle_deg']:.4f} deg (<= {lim[1]}); worst {g['worst_position_m']:.4f} m, "
            f"{g['worst_angle_deg']:.4f} deg; "
            f"{'PASS' if g['passed'] else 'KNOWN MISS: ' + g['known_miss'] if g['known_miss'] else 'FAIL'}"
        )
    n = report["known_misses"]
    known = f" ({n} known miss{'es' if n > 1 else ''})" if n else ""
    lines.append(f"overall: {'PASS' if report['passed'] else 'FAIL'}{known}")
    return "\n".join(lines)
