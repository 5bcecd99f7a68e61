"""The task as data: UAVs, obstacles, target, reward constants, timing (paper sections 6.3, 7.1.2).

A scenario is loaded from YAML (``configs/scenario/paper.yaml``), a dict, or None (the paper's
values), then validated: an unknown key or a value out of range names the key and the allowed range.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields, is_dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ..simulation.uav import STATE_NAMES


def _box(low, high):
    return [float(low), float(high)]


# The paper's initial-state boxes (section 7.2): per UAV pn and pe, shared for the rest.
PAPER_UAV_BOXES = [
    {"pn": _box(0, 100), "pe": _box(0, 100)},
    {"pn": _box(0, 100), "pe": _box(-100, 0)},
    {"pn": _box(-100, 0), "pe": _box(-50, 50)},
]
PAPER_COMMON_BOX = {
    "h": _box(160, 240),
    "u": _box(10, 40),
    "v": _box(1, 5),
    "w": _box(1, 5),
    **{k: _box(-0.5, 0.5) for k in ("phi", "theta", "psi", "p", "q", "r")},
}


@dataclass(frozen=True)
class MissionReward:
    """The ``mission`` variant's terms (jsbsim_env.task.rewards.mission): per UAV and step, each error
    over its scale, capped at ``cap``, weighted; the obstacle proximity term grows as
    (1 - c / (radius + safe_distance))^2 for the least centre distance c the UAV comes to on its
    present course within ``lookahead`` seconds (flown at V_target with ``course_speed: target``,
    so that the term depends on position and heading alone and slowing down near an obstacle does
    not pay); a step in contact costs ``contact`` more."""

    w_slot: float = 1.0  # horizontal distance to the own formation slot, over slot_scale
    slot_scale: float = 100.0
    w_formation: float = 1.0  # mean |d_ij - d_form| over the other UAVs, over d_form
    w_altitude: float = 1.0  # |h - h_target| over altitude_scale
    altitude_scale: float = 20.0
    w_speed: float = 1.0  # |V - V_target| over speed_scale
    speed_scale: float = 10.0
    w_proximity: float = 4.0  # the predicted proximity must outweigh the formation pull that holds a UAV on course
    safe_distance: float = 30.0  # m from an obstacle surface where the proximity cost begins
    lookahead: float = 3.0  # s of straight flight over which the proximity is predicted (0: now)
    course_speed: str = "actual"  # that flight at the UAV's own speed, or at V_target ("target")
    w_shaping: float = 0.0  # pays the fall of the proximity from one step to the next (rewards.mission)
    contact: float = 30.0
    loss: float = 0.0  # a lost UAV (crash or contact that ends the episode) costs this much more, however late
    cap: float = 2.0
    slot_schedule: str = "arrive"  # slots reach the target at the episode's end, or "depart" from the team's start
    slot_cap: float = 2.0  # the slot term's own cap: a low one makes leaving the formation's track cheap
    altitude_cap: float = 2.0  # the altitude term's own cap: a low one makes flying under the obstacles cheap
    altitude_clearance: float = 0.0  # m: nearer an obstacle surface the altitude term fades, to 0 at contact (0: off)

    @property
    def bound(self) -> float:
        """The largest cost of one step."""
        return (
            self.slot_cap * self.w_slot
            + self.altitude_cap * self.w_altitude
            + self.cap * (self.w_formation + self.w_speed + self.w_proximity + self.w_shaping)
            + self.contact
        )

    def rest_bound(self, contact_ends: bool) -> float:
        """The largest cost of a step after which the episode goes on (no contact in it when contact
        ends the episode), shaping aside: it sums over any stretch of steps to at least
        -w_shaping * cap. A crash costs more than this times every step left, plus that, plus
        ``loss`` (``terminal_cost``)."""
        return self.bound - self.cap * self.w_shaping - (self.contact if contact_ends else 0.0)

    def terminal_cost(self, contact_ends: bool, steps_left: int) -> float:
        """What a UAV lost with `steps_left` steps of the episode to go (its crash step included)
        pays: more than the worst possible rest of its episode, plus ``loss``."""
        return self.rest_bound(contact_ends) * steps_left + self.cap * self.w_shaping + self.loss


@dataclass(frozen=True)
class RewardConfig:
    """Eqs. (13)-(16) and their named variants.

    ``paper``: the paper's reward. It can be gamed: sprinting at full throttle lowers the navigation
    term far more than the speed term costs, and an obstacle contact costs little (docs/decisions.md).
    ``tracking``: the navigation term measures the distance to a reference point that moves along
    the start-target line at V_target (arriving early pays nothing), and obstacle contact costs
    100 times more, so that no schedule gain can buy it.
    ``mission``: bounded per-step costs on the quantities the evaluation measures (``MissionReward``:
    the own slot of a formation that moves to the target at V_target, the pair distances, altitude,
    airspeed, obstacle proximity and contact), and a crash that costs more than the worst possible
    rest of the episode. K, the alphas and etas and ``navigation`` belong to the other variants.
    The variant chooses the defaults of ``navigation`` and ``contact_penalty``; every constant can
    still be set by hand.
    """

    variant: str = "paper"
    K: float = 100.0
    alpha_s: float = 0.5
    alpha_f: float = 0.4
    alpha_o: float = 0.1
    eta_h: float = 5.0
    eta_v: float = 2.0
    contact_penalty: float | None = None  # R_obs at contact; default -1000 (paper), -100000 (tracking)
    navigation: str | None = None  # "target" (eq. 12) or "schedule"; default from the variant
    crash_penalty_steps: bool = True  # a crash pays the remaining steps (see FormationEnv)
    mission: MissionReward = field(default_factory=MissionReward)

    VARIANTS = {
        "paper": {"navigation": "target", "contact_penalty": -1000.0},
        "tracking": {"navigation": "schedule", "contact_penalty": -100000.0},
        "mission": {"navigation": "slot", "contact_penalty": -1000.0},
    }

    def resolved(self) -> RewardConfig:
        d = self.VARIANTS[self.variant]
        return replace(
            self,
            navigation=self.navigation or d["navigation"],
            contact_penalty=d["contact_penalty"] if self.contact_penalty is None else self.contact_penalty,
        )


@dataclass(frozen=True)
class ObservationConfig:
    """The paper's observation by default; the extra fields make it Markov enough for memoryless
    policies (jsbsim_env.task.observation)."""

    attitude: bool = False  # own phi, theta
    heading: bool = False  # own sin(psi), cos(psi)
    time: bool = False  # t / episode length
    relative: bool = False  # the other UAVs relative to the own position, in the heading frame
    slot: bool = False  # the own formation slot relative to the own position, in the heading frame
    obstacle_sensor: str = "range"  # range (the paper's) | bearing_range | position | approach
    obstacle_order: str = "range"  # the sensors but range: nearest first, or by approach
    nearest_uavs: int = 0  # others and relative: the K nearest other UAVs, nearest first (0: all, in agent order)
    nearest_obstacles: int = 0  # the obstacle block: its first K obstacles (range: the K nearest) (0: all)
    prior_command: bool = False  # the scripted baseline's command for the coming step (action.prior: scripted)


@dataclass(frozen=True)
class ActionConfig:
    """What the agent's action is. ``prior: none``: the attitude-autopilot command itself.
    ``prior: scripted``: a correction to the scripted baseline's command (residual policy learning,
    Silver et al. 2018): the task core runs the prior registered as ``scripted`` (``jsbsim_env.task.priors``: the
    scripted baseline) on the paper's range-only
    observation, adds the agent's action, bounded by ``residual`` per channel (the throttle by
    ``residual_throttle`` when set), and clips the sum to
    the command box. A zero action flies the scripted baseline. With ``residual_clearance`` D the
    correction fades within D m of an obstacle surface, to none at contact: there the baseline's
    dodge is flown as it is commanded; ``residual_clearance_fades: opposing`` fades only the
    channels whose correction has the sign opposite to the baseline's command (that take it back),
    so that the learner may still dodge harder than the baseline there. ``prior_margin`` sets the
    clearance beyond an obstacle's radius that the baseline's field aims for (its ``margin``)."""

    prior: str = "none"  # none | scripted
    residual: float = 0.5  # rad for theta and phi, throttle fraction for delta_t
    residual_throttle: float = 0.0  # delta_t's own bound (0: residual), to leave speed to the baseline
    residual_clearance: float = 0.0  # m from an obstacle surface within which the correction fades (0: off)
    residual_clearance_fades: str = "all"  # all | opposing: the channels that take the baseline's command back
    prior_margin: float = 0.0  # m beyond an obstacle's radius the baseline's dodge aims for (0: its own)


@dataclass(frozen=True)
class WindConfig:
    """The air the UAVs fly in (jsbsim_env.simulation.wind); calm by default."""

    steady: list = field(default_factory=lambda: [0.0, 0.0, 0.0])  # north, east, down (m/s): the air mass's velocity
    gusts: str = "none"  # Dryden gusts: none | light | moderate | severe
    gust_altitude: str = "low"  # Beard & McLain's Table 4.1: low (50 m) | medium (600 m)

    @property
    def calm(self) -> bool:
        return self.gusts == "none" and not any(self.steady)


@dataclass(frozen=True)
class RandomizeConfig:
    """Airframe uncertainty (jsbsim_env.simulation.airframe): per episode and UAV, each parameter is the book's
    times a factor drawn uniformly from [1 - r, 1 + r], r the value given here; 0 (the default): the
    book's value."""

    mass: float = 0.0
    inertia: float = 0.0  # Jx, Jy, Jz and Jxz together
    C_L_alpha: float = 0.0
    C_D_p: float = 0.0
    C_m_alpha: float = 0.0
    C_m_q: float = 0.0
    k_motor: float = 0.0


@dataclass(frozen=True)
class Scenario:
    num_uavs: int = 3
    num_obstacles: int = 6
    uav_boxes: list = field(default_factory=lambda: [dict(b) for b in PAPER_UAV_BOXES])
    common_box: dict = field(default_factory=lambda: dict(PAPER_COMMON_BOX))
    uav_spacing: float = 100.0  # m: UAV i beyond the listed boxes reuses box i mod n, moved back this far per wrap
    obstacle_radius: float = 20.0
    obstacle_box: dict = field(
        default_factory=lambda: {"pn": _box(400, 700), "pe": _box(-200, 200), "h": _box(150, 250)}
    )
    target: dict = field(default_factory=lambda: {"pn": 1000.0, "pe": 0.0, "h": 200.0})
    V_target: float = 40.0
    d_form: float = 50.0
    d_detection: float = 200.0
    min_separation: float = 5.0  # m: closer UAVs have collided (the episode ends)
    obstacle_contact_ends: bool = False  # not in the paper: an obstacle contact ends the episode, as a crash
    termination: str = "team"  # who terminates when a flight ends: every UAV, or its culprits (own)
    success_distance: float = 100.0  # m from the target line (pn = pn_target) in pe and h at the end
    agent_step: float = 0.5
    episode_steps: int = 50
    sim_hz: float = 120.0
    backend: str = "jsbsim"
    aircraft: str = "aerosonde"
    autopilot: dict = field(default_factory=dict)
    reward: RewardConfig = field(default_factory=RewardConfig)
    observation: ObservationConfig = field(default_factory=ObservationConfig)
    action: ActionConfig = field(default_factory=ActionConfig)
    wind: WindConfig = field(default_factory=WindConfig)
    randomize: RandomizeConfig = field(default_factory=RandomizeConfig)

    # -- derived ------------------------------------------------------------------------------
    @property
    def target_position(self) -> np.ndarray:
        return np.array([self.target["pn"], self.target["pe"], self.target["h"]])

    def initial_box(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """The low and high corners of UAV i's initial 12-state box."""
        n = len(self.uav_boxes)
        box = {**self.common_box, **self.uav_boxes[i % n]}
        shift = -self.uav_spacing * (i // n)
        low = np.array([box[k][0] for k in STATE_NAMES])
        high = np.array([box[k][1] for k in STATE_NAMES])
        low[0] += shift
        high[0] += shift
        return low, high

    def to_dict(self) -> dict:
        return asdict(self)


# Allowed ranges: (low, high) for numbers, a tuple of choices for strings.
_RANGES = {
    "num_uavs": (1, 64),
    "num_obstacles": (0, 256),
    "uav_spacing": (0.0, 1e4),
    "obstacle_radius": (0.1, 1e3),
    "V_target": (10.0, 100.0),
    "d_form": (0.0, 1e4),
    "d_detection": (1.0, 1e5),
    "min_separation": (0.0, 1e3),
    "success_distance": (0.0, 1e5),
    "agent_step": (0.01, 10.0),
    "episode_steps": (1, 100000),
    "sim_hz": (10.0, 2000.0),
    "backend": ("jsbsim", "ode", "ode_numba"),
    "reward.variant": tuple(RewardConfig.VARIANTS),
    "reward.K": (1e-9, 1e12),
    "reward.alpha_s": (0.0, 1e6),
    "reward.alpha_f": (0.0, 1e6),
    "reward.alpha_o": (0.0, 1e6),
    "reward.eta_h": (0.0, 1e6),
    "reward.eta_v": (0.0, 1e6),
    "reward.contact_penalty": (-1e12, 0.0),
    "reward.navigation": ("target", "schedule", "slot"),
    **{
        f"reward.mission.{f.name}": (
            1e-6 if f.name.endswith(("scale", "distance", "cap")) else 0.0,
            60.0 if f.name == "lookahead" else 1e6,
        )
        for f in fields(MissionReward)
        if f.name not in ("course_speed", "slot_schedule")
    },
    "reward.mission.course_speed": ("actual", "target"),
    "reward.mission.slot_schedule": ("arrive", "depart"),
    "observation.obstacle_sensor": ("range", "bearing_range", "position", "approach"),
    "observation.obstacle_order": ("range", "approach"),
    "termination": ("team", "own"),
    "action.prior": ("none", "scripted"),
    "action.residual": (1e-3, 1.0),
    "action.residual_throttle": (0.0, 1.0),
    "action.residual_clearance": (0.0, 1e6),
    "action.residual_clearance_fades": ("all", "opposing"),
    "action.prior_margin": (0.0, 1e3),
    "wind.gusts": ("none", "light", "moderate", "severe"),
    "wind.gust_altitude": ("low", "medium"),
    **{f"randomize.{f.name}": (0.0, 0.5) for f in fields(RandomizeConfig)},
}
_STATE_RANGES = {
    "pn": (-1e5, 1e5),
    "pe": (-1e5, 1e5),
    "h": (0.0, 1e4),
    "u": (-150, 150),
    "v": (-150, 150),
    "w": (-150, 150),
    "phi": (-math.pi, math.pi),
    "theta": (-1.4, 1.4),
    "psi": (-math.pi, math.pi),
    "p": (-30, 30),
    "q": (-30, 30),
    "r": (-30, 30),
}


class ScenarioError(ValueError):
    """A scenario key is unknown or its value is invalid; one line, whatever the key or value hold."""

    def __init__(self, message):
        super().__init__(" ".join(str(message).split()))


class UnknownArgument(ScenarioError, TypeError):
    """An override (an env's keyword argument) that names no scenario key: also a TypeError, as
    Python raises for an unexpected keyword argument and as the RL clients expect (they retry
    without the argument they probed, e.g. TorchRL's ``frameskip``)."""


def _check_override(key: str, parts: list[str]) -> None:
    node = Scenario()
    for depth, p in enumerate(parts):
        if not is_dataclass(node):
            return  # a mapping (target, a box, autopilot): its keys are checked with its values
        names = sorted(f.name for f in fields(node))
        if p not in names:
            where = ".".join(parts[:depth]) or "scenario"
            raise UnknownArgument(
                f"{'.'.join(parts[: depth + 1])}: unknown key in {where}; known keys: {names} "
                f"(unexpected keyword argument {key!r})"
            )
        node = getattr(node, p)


def _check_number(key, value, rng):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ScenarioError(f"{key}: expected a finite number in [{rng[0]}, {rng[1]}], got {value!r}")
    if not rng[0] <= value <= rng[1]:
        raise ScenarioError(f"{key}: {value!r} is outside the allowed range [{rng[0]}, {rng[1]}]")


def _check_box(key, box, names):
    if not isinstance(box, dict):
        raise ScenarioError(f"{key}: expected a mapping of {sorted(names)} to [low, high], got {box!r}")
    for k, v in box.items():
        if k not in names:
            raise ScenarioError(f"{key}.{k}: unknown key; allowed: {sorted(names)}")
        if not (isinstance(v, (list, tuple)) and len(v) == 2):
            raise ScenarioError(f"{key}.{k}: expected [low, high], got {v!r}")
        rng = _STATE_RANGES.get(k, (-1e5, 1e5))
        for x in v:
            _check_number(f"{key}.{k}", x, rng)
        if v[0] > v[1]:
            raise ScenarioError(f"{key}.{k}: low {v[0]} is above high {v[1]}")


def _build(cls, data: dict, prefix: str = ""):
    known = {f.name: f for f in fields(cls)}
    unknown = sorted(set(data) - set(known))
    if unknown:
        where = prefix.rstrip(".") or "scenario"
        raise ScenarioError(f"{prefix}{unknown[0]}: unknown key in {where}; known keys: {sorted(known)}")
    values, defaults = {}, cls()
    for name, value in data.items():
        default = getattr(defaults, name)
        if is_dataclass(default):
            if not isinstance(value, dict):
                raise ScenarioError(f"{prefix}{name}: expected a mapping, got {value!r}")
            value = _build(type(default), value, f"{prefix}{name}.")
        values[name] = value
    return cls(**values)


def validate(s: Scenario) -> Scenario:
    for key, rng in _RANGES.items():
        value = s
        for attr in key.split("."):
            value = getattr(value, attr)
        if value is None:
            continue
        if isinstance(rng[0], str):
            if value not in rng:
                raise ScenarioError(f"{key}: {value!r} is not one of {list(rng)}")
        else:
            _check_number(key, value, rng)
    for key in ("num_uavs", "num_obstacles", "episode_steps"):
        if not isinstance(getattr(s, key), int) or isinstance(getattr(s, key), bool):
            raise ScenarioError(f"{key}: expected an integer, got {getattr(s, key)!r}")
    for key, most in (("nearest_uavs", s.num_uavs - 1), ("nearest_obstacles", s.num_obstacles)):
        k = getattr(s.observation, key)
        if not isinstance(k, int) or isinstance(k, bool) or not 0 <= k <= most:
            raise ScenarioError(f"observation.{key}: expected an integer in [0, {most}] (0: all), got {k!r}")
    flags = {
        "obstacle_contact_ends": s.obstacle_contact_ends,
        "reward.crash_penalty_steps": s.reward.crash_penalty_steps,
    }
    flags.update(
        {
            f"observation.{f.name}": getattr(s.observation, f.name)
            for f in fields(ObservationConfig)
            if f.type in (bool, "bool")
        }
    )
    for key, value in flags.items():
        if not isinstance(value, bool):
            raise ScenarioError(f"{key}: expected true or false, got {value!r}")
    if s.observation.obstacle_sensor == "range" and s.observation.obstacle_order != "range":
        raise ScenarioError(  # the paper's sensor lists the obstacles in their own order: nothing to sort
            f"observation.obstacle_order: {s.observation.obstacle_order} orders the obstacles of the other sensors;"
            " the range sensor keeps the obstacles' order (set observation.obstacle_order: range)"
        )
    if s.observation.prior_command and s.action.prior != "scripted":
        raise ScenarioError(
            f"observation.prior_command: there is no baseline command to observe with action.prior: {s.action.prior}"
            " (set action.prior: scripted)"
        )
    if s.action.residual_clearance and s.action.prior != "scripted":
        raise ScenarioError(
            f"action.residual_clearance: there is no correction to fade with action.prior: {s.action.prior}"
            " (set action.prior: scripted)"
        )
    if s.action.prior_margin and s.action.prior != "scripted":
        raise ScenarioError(
            f"action.prior_margin: there is no baseline to set with action.prior: {s.action.prior}"
            " (set action.prior: scripted)"
        )
    if s.action.residual_clearance_fades != "all" and not s.action.residual_clearance:
        raise ScenarioError(
            f"action.residual_clearance_fades: {s.action.residual_clearance_fades} fades nothing without"
            " action.residual_clearance (set the distance D > 0)"
        )
    if not isinstance(s.uav_boxes, list) or not s.uav_boxes:
        raise ScenarioError("uav_boxes: expected a non-empty list of per-UAV boxes")
    for i, b in enumerate(s.uav_boxes):
        _check_box(f"uav_boxes[{i}]", b, set(STATE_NAMES))
    _check_box("common_box", s.common_box, set(STATE_NAMES))
    for i in range(len(s.uav_boxes)):
        missing = [k for k in STATE_NAMES if k not in {**s.common_box, **s.uav_boxes[i]}]
        if missing:
            raise ScenarioError(f"uav_boxes[{i}]: no range for {missing} (in the box or common_box)")
    _check_box("obstacle_box", s.obstacle_box, {"pn", "pe", "h"})
    if set(s.obstacle_box) != {"pn", "pe", "h"}:
        raise ScenarioError("obstacle_box: needs pn, pe and h")
    if not isinstance(s.target, dict) or set(s.target) != {"pn", "pe", "h"}:
        raise ScenarioError(f"target: expected a mapping with pn, pe, h, got {s.target!r}")
    for k, v in s.target.items():
        _check_number(f"target.{k}", v, _STATE_RANGES[k])
    w = s.wind.steady
    if not (isinstance(w, (list, tuple)) and len(w) == 3):
        raise ScenarioError(f"wind.steady: expected [north, east, down] in m/s, got {w!r}")
    for k, v in zip(("north", "east", "down"), w, strict=True):
        _check_number(f"wind.steady.{k}", v, (-30.0, 30.0))
    steps = s.agent_step * s.sim_hz
    if abs(steps - round(steps)) > 1e-6:
        raise ScenarioError(f"agent_step: {s.agent_step} s is not a whole number of frames at sim_hz={s.sim_hz}")
    from ..simulation.autopilot import AutopilotGains

    if s.autopilot is not None and not isinstance(s.autopilot, dict):
        raise ScenarioError(f"autopilot: expected a mapping of gain names to numbers, got {s.autopilot!r}")
    try:
        AutopilotGains.from_dict(s.autopilot)
    except (ValueError, TypeError) as exc:
        raise ScenarioError(f"autopilot: {exc}") from None
    return s


def load_scenario(config: Any = None, **overrides) -> Scenario:
    """A validated Scenario from None (the paper's), a YAML path, the name of a shipped scenario
    ("paper", "tracking"), a dict or a Scenario, plus overrides."""
    if config is None:
        data = {}
    elif isinstance(config, Scenario):
        data = {f.name: getattr(config, f.name) for f in fields(Scenario)}
        data = {k: (asdict(v) if is_dataclass(v) else v) for k, v in data.items()}
    elif isinstance(config, (str, Path)):
        from ..resources import scenario_file, shipped_scenarios

        path = Path(config)
        if not path.is_file():
            path = scenario_file(config) or path  # "tracking" or configs/scenario/tracking.yaml: the shipped file
        if not path.is_file():
            raise ScenarioError(
                f"scenario file not found: {config}; shipped scenarios: {', '.join(shipped_scenarios())}"
            )
        try:
            data = yaml.safe_load(path.read_text()) or {}
        except yaml.YAMLError as e:
            raise ScenarioError(f"{path}: not valid YAML: {e}") from None
        except (OSError, UnicodeDecodeError) as e:
            raise ScenarioError(f"{path}: cannot read it: {e}") from None
        if not isinstance(data, dict):
            raise ScenarioError(f"{path}: expected a mapping at the top level")
    elif isinstance(config, dict):
        data = dict(config)
    else:
        raise ScenarioError(f"config must be None, a path, a dict or a Scenario, got {type(config).__name__}")
    for key, value in overrides.items():  # dotted keys reach nested sections: reward__variant or "reward.variant"
        parts = key.replace("__", ".").split(".")
        _check_override(key, parts)
        node = data
        for p in parts[:-1]:
            node = node.setdefault(p, {})
            if not isinstance(node, dict):
                raise ScenarioError(f"{key}: {p} is not a section")
        node[parts[-1]] = value
    return validate(_build(Scenario, data))
