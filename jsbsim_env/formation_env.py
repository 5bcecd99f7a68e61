"""N fixed-wing UAVs flying in formation through M spherical obstacles: a PettingZoo ParallelEnv.

The paper's task (sections 6.3, 7.2) with its values as defaults (``Scenario``). Each UAV observes
its own position and velocity, the other UAVs' positions and its distance to every obstacle surface
(clipped at d_detection), plus the optional blocks of ``observation.ObservationLayout``, and commands
[theta, phi, delta_t] to its attitude autopilot every 0.5 s. Rewards: ``rewards.paper`` (the paper's
and the tracking variant) or ``rewards.mission``.

Termination: obstacle contact does not end the episode (unless ``obstacle_contact_ends``), it pays
the contact penalty on every step in contact and counts as a collision; ground contact, two UAVs
closer than ``min_separation`` and a diverged simulation end it for all UAVs. With ``termination:
team`` every UAV then terminates, with ``own`` only the UAVs that caused the end (the others are
truncated: their episode was cut, not lost); each terminated UAV receives a terminal cost so that a
crash never raises its return: the remaining steps times (its worst step reward of the episode so
far, the crash step's included, plus the weighted contact penalty) for the paper's reward, more than
the worst possible rest of the episode for the mission's.
The episode is truncated after ``episode_steps``.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from . import metrics, rewards
from .airframe import Airframes
from .geometry import assign_slots, closest_approach, inertial_velocity, mission_slots
from .observation import FlightView, ObservationLayout
from .render import RerunRendering
from .scenario import Scenario, load_scenario
from .step_record import EpisodeStart, StepRecord
from .uav import ENVELOPE, UAV, SimulationDiverged
from .wind import Air

ACTION_LOW = np.array([-0.5, -0.5, 0.0], dtype=np.float32)  # theta_cmd, phi_cmd (rad), delta_t
ACTION_HIGH = np.array([0.5, 0.5, 1.0], dtype=np.float32)


class FormationEnv(RerunRendering, ParallelEnv):
    metadata = {"name": "jsbsim_formation_v0", "render_modes": ["rerun"], "is_parallelizable": True}

    def __init__(
        self, config=None, backend: str | None = None, render_mode: str | None = None, recording=None, **overrides
    ):
        """config: None (the paper's scenario), a YAML path, a dict or a Scenario; overrides: scenario
        keys (``num_uavs=5``, ``reward__variant="tracking"``). With render_mode="rerun" every episode is
        recorded to `recording`: an .rrd path, a rerun RecordingStream, or None (a memory recording)."""
        if backend is not None:
            overrides["backend"] = backend
        self.scenario: Scenario = load_scenario(config, **overrides)
        s = self.scenario
        self.possible_agents = [f"uav_{i}" for i in range(s.num_uavs)]
        self.agents: list[str] = []
        self.N, self.M = s.num_uavs, s.num_obstacles
        self.reward_cfg = s.reward.resolved()
        self.uav = UAV(backend=s.backend, aircraft=s.aircraft, sim_hz=s.sim_hz, batch=self.N, gains=s.autopilot)
        self.air = Air(s.wind, s.V_target, 1.0 / s.sim_hz)
        self.airframes = Airframes(s.randomize)
        self.airframe = None  # the episode's factors on airframe.SCALED, (N, 7); None: the book's
        self._build_spaces()
        self.np_random = np.random.default_rng()
        self._init_rendering(render_mode, recording)
        self._others = [np.array([j for j in range(self.N) if j != i], dtype=int) for i in range(self.N)]

    # -- spaces -------------------------------------------------------------------------------
    def _build_spaces(self):
        s = self.scenario
        lows = np.array([s.initial_box(i)[0] for i in range(self.N)])
        highs = np.array([s.initial_box(i)[1] for i in range(self.N)])
        reach = s.episode_steps * s.agent_step * ENVELOPE["airspeed_max"]  # how far a UAV can fly
        P = float(
            max(np.abs(lows[:, :2]).max(), np.abs(highs[:, :2]).max(), abs(s.target["pn"]), abs(s.target["pe"])) + reach
        )
        H = float(max(highs[:, 2].max(), s.target["h"]) + reach)
        Vm = ENVELOPE["airspeed_max"]
        self.observation_layout = ObservationLayout(s, P, H, Vm, command_box=(ACTION_LOW, ACTION_HIGH))
        self._observation_space = self.observation_layout.space
        self._prior, self._prior_command = None, None
        if s.action.prior == "scripted":  # the agent corrects the baseline's command (ActionConfig)
            from .policies import ScriptedPolicy

            a = s.action
            r = np.array([a.residual, a.residual, a.residual_throttle or a.residual], dtype=np.float32)
            self._action_space = spaces.Box(-r, r, dtype=np.float32)
            o = replace(
                s.observation,
                obstacle_sensor="range",
                obstacle_order="range",
                nearest_uavs=0,
                nearest_obstacles=0,
                prior_command=False,
            )
            self._prior_layout = ObservationLayout(replace(s, observation=o), P, H, Vm)
            gains = {"margin": a.prior_margin} if a.prior_margin else {}
            self._prior = ScriptedPolicy(self, layout=self._prior_layout, **gains)
        else:
            self._action_space = spaces.Box(ACTION_LOW, ACTION_HIGH, dtype=np.float32)
        # Global state for centralised critics: every UAV's 12 states, the obstacle centres, time.
        x_lo = [
            -P,
            -P,
            -1.0,
            -Vm,
            -Vm,
            -Vm,
            -np.pi,
            -np.pi / 2,
            -np.pi,
            -ENVELOPE["rate_max"],
            -ENVELOPE["rate_max"],
            -ENVELOPE["rate_max"],
        ]
        x_hi = [
            P,
            P,
            H,
            Vm,
            Vm,
            Vm,
            np.pi,
            np.pi / 2,
            np.pi,
            ENVELOPE["rate_max"],
            ENVELOPE["rate_max"],
            ENVELOPE["rate_max"],
        ]
        ob = s.obstacle_box
        self._state_low = np.array(
            x_lo * self.N + [ob["pn"][0], ob["pe"][0], ob["h"][0]] * self.M + [0.0], dtype=np.float32
        )
        self._state_high = np.array(
            x_hi * self.N + [ob["pn"][1], ob["pe"][1], ob["h"][1]] * self.M + [1.0], dtype=np.float32
        )
        self.state_space = spaces.Box(self._state_low, self._state_high, dtype=np.float32)

    # The stored objects, as PettingZoo asks (the same object on every call); no cache that would
    # keep the env, and its FDMs, alive.
    def observation_space(self, agent):
        return self._observation_space

    def action_space(self, agent):
        return self._action_space

    # -- episode ------------------------------------------------------------------------------
    def reset(self, seed=None, options=None):
        if seed is not None:
            self.np_random = np.random.default_rng(seed)
        s = self.scenario
        rng = self.np_random
        x0 = np.array([rng.uniform(*s.initial_box(i)) for i in range(self.N)])
        ob = s.obstacle_box
        self.obstacles = (
            np.column_stack([rng.uniform(*ob[k], size=self.M) for k in ("pn", "pe", "h")])
            if self.M
            else np.zeros((0, 3))
        )
        self._x = self.air.reset(self.uav, x0, rng, round(self.duration * s.sim_hz))  # its draws come last
        self.airframe = self.airframes.reset(self.uav, rng)  # but the airframe's: gusts as without it
        self._start = self._x[:, 0:3].copy()
        self.t = 0
        offsets = mission_slots(self.N, s.d_form)
        if s.reward.mission.slot_schedule == "depart":  # the slots' mean, as the UAVs' (all slots taken)
            self._slot_pn0 = float(self._start[:, 0].mean())
        else:
            self._slot_pn0 = s.target_position[0] - s.V_target * self.duration
        centre = rewards.slot_centre(0.0, self._slot_pn0, s.target_position, s.V_target)
        self._slot_offsets = offsets[assign_slots(self._start[:, :2], centre[:2] + offsets)]
        self.agents = list(self.possible_agents)
        self._metric_sums = np.zeros(3)
        self._worst = np.full(self.N, np.inf)
        self._contact = False
        self._crashed = False
        self._measure()
        self._near = self._proximity() if self.reward_cfg.variant == "mission" else None
        self._accumulate_metrics()
        if self.recorder is not None:
            self.recorder.reset(
                EpisodeStart.of(s, self.possible_agents, self.uav_states, self.obstacles, air=self.uav.air)
            )
        view = self._view()
        if self._prior is not None:
            self._prior.reset()
            self._plan_prior(view)
        obs = self._observations(view)
        infos = {a: {"distances": self._distance_info(i)} for i, a in enumerate(self.agents)}
        return obs, infos

    def _measure(self):
        pos = self._x[:, 0:3]
        self._pos = pos
        self._V = np.sqrt((self._x[:, 3:6] ** 2).sum(axis=1)) if self.air.calm else self.uav.airspeed
        self._vel = inertial_velocity(self._x)  # [north, east, up]: the obstacle sensor's and proximity's course
        self._pair = rewards.pair_distances(pos)
        self._obs_dist = rewards.obstacle_distances(pos, self.obstacles, self.scenario.obstacle_radius)

    def _accumulate_metrics(self):
        s = self.scenario
        self._metric_sums += (
            metrics.e_d(self._pair, s.d_form),
            metrics.e_h(self._pos[:, 2], s.target["h"]),
            metrics.e_v(self._V, s.V_target),
        )

    def _actions(self, actions) -> np.ndarray:
        if not isinstance(actions, dict):
            raise ValueError(f"actions must be a dict of agent -> action, got {type(actions).__name__}")
        cmds = np.empty((self.N, 3))
        for i, agent in enumerate(self.possible_agents):
            if agent not in actions:
                raise ValueError(f"actions: missing the action of agent {agent!r}")
            a = np.asarray(actions[agent], dtype=float)
            if a.shape != (3,):
                raise ValueError(f"action of {agent!r} must have shape (3,) [theta, phi, delta_t], got {a.shape}")
            if not np.isfinite(a).all():
                raise ValueError(f"action of {agent!r} must be finite, got {a.tolist()}")
            cmds[i] = a
        extra = sorted(set(actions) - set(self.possible_agents))
        if extra:
            raise ValueError(f"actions: unknown agent(s) {extra}; agents are {self.possible_agents}")
        cmds = np.minimum(np.maximum(cmds, self._action_space.low), self._action_space.high)
        if self._prior is not None:
            D = self.scenario.action.residual_clearance
            if D and self._obs_dist.size:
                fade = np.clip(self._obs_dist.min(axis=1, keepdims=True) / D, 0.0, 1.0)
                if self.scenario.action.residual_clearance_fades == "opposing":
                    fade = np.where(cmds * self._prior_command < 0, fade, 1.0)
                cmds = cmds * fade
            cmds = cmds + self._prior_command
        return np.minimum(np.maximum(cmds, ACTION_LOW), ACTION_HIGH)

    def step(self, actions):
        if not self.agents:
            raise RuntimeError("the episode is over: call reset()")
        s, rc = self.scenario, self.reward_cfg
        cmds = self._actions(actions)
        reason = None
        try:
            self._x = self.uav.step_attitude(cmds, seconds=s.agent_step)
        except SimulationDiverged as exc:  # the state before the step stays the last valid one
            reason = exc.reason
        self.t += 1
        self._measure()

        parts = self._reward_parts()
        reward = sum(parts.values())
        self._worst = np.minimum(self._worst, reward)  # per UAV, the worst step reward of the episode so far
        contact = (self._obs_dist <= 0).any(axis=1) if self.M else np.zeros(self.N, dtype=bool)
        self._contact |= bool(contact.any())

        # Events that end the flight of all UAVs, and the UAVs that caused them (all on divergence).
        culprit = np.ones(self.N, dtype=bool)
        if reason is None and (self._pos[:, 2] <= 0).any():
            culprit = self._pos[:, 2] <= 0
            reason = f"ground contact: UAV {np.nonzero(culprit)[0].tolist()}"
        if reason is None and self.N > 1:
            close = np.argwhere(np.triu(self._pair < s.min_separation, 1))
            if close.size:
                i, j = close[0]
                culprit = np.zeros(self.N, dtype=bool)
                culprit[close.ravel()] = True
                reason = f"UAVs {i} and {j} collided ({self._pair[i, j]:.1f} m < min_separation {s.min_separation} m)"
        crashed = reason is not None
        if reason is None and s.obstacle_contact_ends and contact.any():
            culprit = contact
            reason = f"obstacle contact: UAV {np.nonzero(contact)[0].tolist()}"
        ended = reason is not None
        # termination "own": only the culprits terminate and pay; the episode is cut for the others
        term = np.full(self.N, ended) & (culprit if s.termination == "own" else True)
        trunc = np.full(self.N, not ended and self.t >= s.episode_steps) | (ended & ~term)
        parts["terminal"] = np.zeros(self.N)
        if ended:
            self._crashed |= crashed
            if rc.variant == "mission":  # more than the worst possible rest of the episode costs
                cost = rc.mission.terminal_cost(s.obstacle_contact_ends, s.episode_steps + 1 - self.t)
                parts["terminal"] = np.where(term, -cost, 0.0)
            elif rc.crash_penalty_steps:
                # the episode's worst step reward, not the crash step's (which may be its best)
                remaining = s.episode_steps - self.t
                parts["terminal"] = np.where(
                    term, remaining * (self._worst + rc.alpha_o * rc.contact_penalty / rc.K), 0.0
                )
            reward = reward + parts["terminal"]
        self._accumulate_metrics()

        view = self._view()
        done = ended or self.t >= s.episode_steps
        if self._prior is not None and (not done or s.observation.prior_command):
            self._plan_prior(view)  # before the observation, which may hold the command
        obs = self._observations(view)
        agents = self.agents
        rew = {a: float(reward[i]) for i, a in enumerate(agents)}
        infos = {}
        for i, a in enumerate(agents):
            infos[a] = {
                "reward_components": {k: float(v[i]) for k, v in parts.items()},
                "command": cmds[i].copy(),  # [theta, phi, delta_t] flown: the action (plus the prior's), clipped
                "distances": self._distance_info(i),
                "obstacle_contact": bool(contact[i]),
                "termination": reason,
            }
        if done:
            em = self.episode_metrics(alive=not ended)
            for a in agents:
                infos[a]["episode_metrics"] = em
            self.agents = []
        terms = {a: bool(term[i]) for i, a in enumerate(agents)}
        truncs = {a: bool(trunc[i]) for i, a in enumerate(agents)}
        if self.recorder is not None:
            self.recorder.step(
                StepRecord(self.t, self.uav_states, cmds, reward, parts, contact, reason, done, self.uav.air)
            )
        return obs, rew, terms, truncs, infos

    def _reward_parts(self) -> dict[str, np.ndarray]:
        s, rc = self.scenario, self.reward_cfg
        if rc.variant == "mission":
            near_before, self._near = self._near, self._proximity()
            return rewards.mission(
                self._pos,
                self._V,
                self.slot_positions,
                self._pair,
                self._obs_dist,
                self._near,
                s.target_position,
                s.V_target,
                s.d_form,
                rc.mission,
                near_before,
            )
        if rc.navigation == "schedule":
            ref = rewards.schedule_point(self._start, s.target_position, s.V_target, self.t * s.agent_step)
        else:
            ref = np.broadcast_to(s.target_position, self._pos.shape)
        return rewards.paper(
            self._pos,
            self._V,
            self._pair,
            self._obs_dist,
            ref,
            s.target_position,
            s.V_target,
            s.d_form,
            s.d_detection,
            rc,
        )

    def _proximity(self) -> np.ndarray:
        m = self.reward_cfg.mission
        vel = self._vel
        if m.course_speed == "target":
            speed = np.linalg.norm(vel, axis=1, keepdims=True)
            vel = vel * (self.scenario.V_target / np.maximum(speed, 1e-9))
        ahead = closest_approach(self._pos, vel, self.obstacles, m.lookahead)
        return rewards.proximity(ahead, self.scenario.obstacle_radius, m)

    @property
    def duration(self) -> float:
        """Episode length in seconds."""
        return self.scenario.episode_steps * self.scenario.agent_step

    @property
    def slot_positions(self) -> np.ndarray:
        """(N, 3) the UAVs' slots now: a formation of mission_slots that flies along the target line
        at V_target and reaches the target at the episode's end (``slot_schedule: arrive``) or leaves
        level with the team's mean start (``depart``: a team that flies V_target keeps its slots);
        UAVs take the slots nearest their start."""
        s = self.scenario
        c = rewards.slot_centre(self.t * s.agent_step, self._slot_pn0, s.target_position, s.V_target)
        out = np.tile(c, (self.N, 1))
        out[:, :2] += self._slot_offsets
        return out

    def episode_metrics(self, alive: bool) -> dict:
        s = self.scenario
        E_d, E_h, E_v = self._metric_sums
        # collision: an obstacle contact or a crash (ground, two UAVs, divergence), both also apart.
        return {
            "E_d": float(E_d),
            "E_h": float(E_h),
            "E_v": float(E_v),
            "collision": float(self._contact or self._crashed),
            "obstacle_contact": float(self._contact),
            "crash": float(self._crashed),
            "success": float(metrics.success(self._pos, s.target_position, s.success_distance, alive)),
        }

    # -- observations and state ---------------------------------------------------------------
    def _view(self) -> FlightView:
        s = self.scenario
        return FlightView(
            self._x, self._vel, self._obs_dist, self.obstacles, self.slot_positions, self.t / s.episode_steps
        )

    def _observations(self, view: FlightView | None = None) -> dict:
        view = view or self._view()
        if self.scenario.observation.prior_command:
            view = replace(view, prior_command=self._prior_command)
        return dict(zip(self.possible_agents, self.observation_layout.observe(view), strict=True))

    def _plan_prior(self, view: FlightView) -> None:
        """The baseline's command for the coming step, from its own observation (once a step: it
        keeps a memory of the episode)."""
        cmd = self._prior(dict(zip(self.possible_agents, self._prior_layout.observe(view), strict=True)))
        self._prior_command = np.array([cmd[a] for a in self.possible_agents], dtype=float)

    def _distance_info(self, i: int) -> dict:
        return {
            "uavs": self._pair[i, self._others[i]].copy(),
            "obstacles": self._obs_dist[i].copy(),
            "nearest_obstacle": float(self._obs_dist[i].min()) if self.M else float("inf"),
        }

    def state(self) -> np.ndarray:
        s = np.concatenate(
            [np.nan_to_num(self._x).ravel(), self.obstacles.ravel(), [self.t / self.scenario.episode_steps]]
        )
        return np.clip(s, self._state_low, self._state_high).astype(np.float32)

    @property
    def prior_command(self) -> np.ndarray | None:
        """(N, 3) the scripted baseline's command for the coming step, to which the actions are added
        (``action.prior: scripted``); None without a prior or before the first reset."""
        return None if self._prior_command is None else self._prior_command.copy()

    @property
    def uav_states(self) -> np.ndarray:
        """(N, 12) states of the UAVs, SI and rad."""
        return self._x.copy()
