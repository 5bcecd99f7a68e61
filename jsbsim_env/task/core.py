"""The formation task over arrays: E episodes of N UAVs and M obstacles stepped at once.

Every quantity of the task has a leading episode axis: the states (E, N, 12), the obstacle fields
(E, M, 3), the observation (E, N, D), the reward terms and terminations (E, N), the episode metrics
(E,). A step is one backend call for all E x N aircraft and array arithmetic for the rest; no loop
over episodes or UAVs but where an episode begins or ends (its draws come from its own generator,
its end from its own reason) and in the scripted prior, which keeps one memory per episode.

The two shells stand on this one core: ``FormationEnv`` (PettingZoo, E = 1) and
``FormationVecEnv`` (arrays, E episodes, autoreset); what one flies, the other flies to the bit.

Episode rules (the paper's task, sections 6.3, 7.2; the scenario's options):
obstacle contact pays the contact penalty on every step in contact and counts as a collision, and
ends the episode only with ``obstacle_contact_ends``; ground contact, two UAVs closer than
``min_separation`` and a diverged simulation end it for all UAVs. With ``termination: team`` every
UAV then terminates, with ``own`` only the UAVs that caused the end (the others are truncated:
their episode was cut, not lost); each terminated UAV receives a terminal cost so that a crash
never raises its return: the remaining steps times (its worst step reward of the episode so far,
the crash step's included, plus the weighted contact penalty) for the paper's reward, more than the
worst possible rest of the episode for the mission's. The episode is truncated after
``episode_steps``.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, replace
from types import SimpleNamespace

import numpy as np
from gymnasium import spaces

from ..geometry import assign_slots, closest_approach, inertial_velocity, mission_slots, ned_to_body
from ..simulation.airframe import Airframes
from ..simulation.uav import ENVELOPE, UAV, SimulationDiverged
from ..simulation.wind import Air
from . import metrics, rewards
from .observation import FlightView, ObservationLayout
from .priors import prior_factory
from .scenario import Scenario

ACTION_LOW = np.array([-0.5, -0.5, 0.0], dtype=np.float32)  # theta_cmd, phi_cmd (rad), delta_t
ACTION_HIGH = np.array([0.5, 0.5, 1.0], dtype=np.float32)


@dataclass
class Transition:
    """What one step of the E episodes gave (arrays with the leading episode axis)."""

    reward: np.ndarray  # (E, N)
    parts: dict  # reward term -> (E, N); "terminal" included
    terminated: np.ndarray  # (E, N) bool
    truncated: np.ndarray  # (E, N) bool
    done: np.ndarray  # (E,) bool: the episode ended
    command: np.ndarray  # (E, N, 3) the attitude command flown (the action, plus the prior's), clipped
    contact: np.ndarray  # (E, N) bool: in contact with an obstacle
    reasons: list  # (E,) why the episode ended, None where it goes on
    metrics: dict  # metric -> (E,) the episode metrics, valid where done


class FormationTask:
    """E episodes of the formation task. ``reset(rows, rngs)`` starts the episodes `rows` with
    draws from their generators; ``step(actions)`` steps all of them; ``observe()``, ``state()``."""

    def __init__(self, scenario: Scenario, num_envs: int = 1):
        if not isinstance(num_envs, int) or isinstance(num_envs, bool) or num_envs < 1:
            raise ValueError(f"num_envs must be a positive integer, got {num_envs!r}")
        s = self.scenario = scenario
        self.E, self.N, self.M = num_envs, s.num_uavs, s.num_obstacles
        self.possible_agents = [f"uav_{i}" for i in range(self.N)]
        self.reward_cfg = s.reward.resolved()
        self.uav = UAV(
            backend=s.backend, aircraft=s.aircraft, sim_hz=s.sim_hz, batch=self.E * self.N, gains=s.autopilot
        )
        self.air = Air(s.wind, s.V_target, 1.0 / s.sim_hz)
        self.airframes = Airframes(s.randomize)
        self.frames = round(self.duration * s.sim_hz)
        self._build_spaces()
        E, N, M = self.E, self.N, self.M
        self.x = np.zeros((E, N, 12))
        self.obstacles = np.zeros((E, M, 3))
        self.start = np.zeros((E, N, 3))
        self.t = np.zeros(E, dtype=int)
        self.slot_pn0 = np.zeros(E)
        self.slot_offsets = np.zeros((E, N, 2))
        self.metric_sums = np.zeros((E, 3))
        self.worst = np.full((E, N), np.inf)
        self.contact_seen = np.zeros(E, dtype=bool)
        self.crashed = np.zeros(E, dtype=bool)
        self.near = np.zeros((E, N))
        self.airframe = None  # (E, N, 7) the episodes' factors on airframe.SCALED; None: the book's
        self.prior_command = None  # (E, N, 3) the scripted baseline's command for the coming step
        self._began = np.zeros(E, dtype=bool)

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
        self.priors = None
        if s.action.prior != "none":  # the agent corrects the prior's command (ActionConfig)
            a = s.action
            r = np.array([a.residual, a.residual, a.residual_throttle or a.residual], dtype=np.float32)
            self.action_space = spaces.Box(-r, r, dtype=np.float32)
            o = replace(
                s.observation,
                obstacle_sensor="range",
                obstacle_order="range",
                nearest_uavs=0,
                nearest_obstacles=0,
                prior_command=False,
            )
            self.prior_layout = ObservationLayout(replace(s, observation=o), P, H, Vm)
            gains = {"margin": a.prior_margin} if a.prior_margin else {}
            env = SimpleNamespace(  # what the baseline reads of its env
                scenario=s, possible_agents=self.possible_agents, action_space=lambda agent: self.action_space
            )
            one = prior_factory(s.action.prior)(env, layout=self.prior_layout, **gains)  # task.priors
            self.priors = [one] + [copy.deepcopy(one) for _ in range(self.E - 1)]  # a memory per episode
        else:
            self.action_space = spaces.Box(ACTION_LOW, ACTION_HIGH, dtype=np.float32)
        # Global state for centralised critics: every UAV's 12 states, the obstacle centres, time.
        r = ENVELOPE["rate_max"]
        x_lo = [-P, -P, -1.0, -Vm, -Vm, -Vm, -np.pi, -np.pi / 2, -np.pi, -r, -r, -r]
        x_hi = [P, P, H, Vm, Vm, Vm, np.pi, np.pi / 2, np.pi, r, r, r]
        ob = s.obstacle_box
        self.state_low = np.array(x_lo * self.N + [ob["pn"][0], ob["pe"][0], ob["h"][0]] * self.M + [0.0], np.float32)
        self.state_high = np.array(x_hi * self.N + [ob["pn"][1], ob["pe"][1], ob["h"][1]] * self.M + [1.0], np.float32)
        self.state_space = spaces.Box(self.state_low, self.state_high, dtype=np.float32)

    @property
    def duration(self) -> float:
        """Episode length in seconds."""
        return self.scenario.episode_steps * self.scenario.agent_step

    # -- episodes -----------------------------------------------------------------------------
    def reset(self, rows, rngs) -> None:
        """Start the episodes `rows` (indices), each drawing from its generator in `rngs` (one per
        row): the UAVs' starts, the obstacles, the gusts, then the airframes."""
        s, N, M = self.scenario, self.N, self.M
        rows = np.asarray(rows, dtype=int)
        if not len(rows):
            return
        ob = s.obstacle_box
        x0 = np.empty((len(rows), N, 12))
        gusts = [] if self.air.gusts is not None and not self.air.calm else None
        scales = [] if not self.airframes.off else None
        for k, (e, rng) in enumerate(zip(rows, rngs, strict=True)):
            x0[k] = [rng.uniform(*s.initial_box(i)) for i in range(N)]
            self.obstacles[e] = (
                np.column_stack([rng.uniform(*ob[c], size=M) for c in ("pn", "pe", "h")]) if M else np.zeros((0, 3))
            )
            if gusts is not None:
                gusts.append(self.air.draw(rng, N, self.frames))
            if scales is not None:  # the airframe's draws come last: gusts as without them
                scales.append(self.airframes.draw(rng, N))
        aircraft = (rows[:, None] * N + np.arange(N)).ravel()
        g = None if gusts is None else np.concatenate(gusts)
        x = self.air.reset(self.uav, x0.reshape(-1, 12), g, aircraft).reshape(self.E, N, 12)
        if scales is not None:
            self.uav.set_airframe(np.concatenate(scales), rows=aircraft)
            if self.airframe is None:
                self.airframe = np.ones((self.E, N, len(self.airframes.bounds)))
            self.airframe[rows] = scales
        self.x[rows] = x[rows]
        self.start[rows] = self.x[rows, :, 0:3]
        self.t[rows] = 0
        offsets = mission_slots(N, s.d_form)
        if s.reward.mission.slot_schedule == "depart":  # the slots' mean, as the UAVs' (all slots taken)
            self.slot_pn0[rows] = self.start[rows, :, 0].mean(axis=-1)
        else:
            self.slot_pn0[rows] = s.target_position[0] - s.V_target * self.duration
        centre = rewards.slot_centre(0.0, self.slot_pn0[rows], s.target_position, s.V_target)
        for k, e in enumerate(rows):  # an assignment problem per episode, once
            self.slot_offsets[e] = offsets[assign_slots(self.start[e, :, :2], centre[k, :2] + offsets)]
        self.metric_sums[rows] = 0.0
        self.worst[rows] = np.inf
        self.contact_seen[rows] = False
        self.crashed[rows] = False
        self._began[rows] = True
        self._measure()
        if self.reward_cfg.variant == "mission":
            self.near[rows] = self._proximity()[rows]
        self._accumulate_metrics(rows)
        if self.priors is not None:
            for e in rows:
                self.priors[e].reset()
            self._plan_prior(rows)

    def step(self, actions: np.ndarray) -> Transition:
        """Step every episode with actions (E, N, 3) (finite; clipped to the action space)."""
        if not self._began.all():
            raise RuntimeError(f"reset the episodes {np.nonzero(~self._began)[0].tolist()} before stepping")
        s, rc, E, N = self.scenario, self.reward_cfg, self.E, self.N
        cmds = self._commands(actions)
        diverged = np.zeros(E, dtype=bool)
        detail = {}
        x_before = self.x
        try:
            x = self.uav.step_attitude(cmds.reshape(-1, 3), seconds=s.agent_step)
        except SimulationDiverged as exc:  # the episodes of the diverged aircraft keep their last valid state
            x = exc.state
            for i, why in zip(exc.index.tolist(), exc.reasons, strict=True):
                diverged[i // N] = True
                detail.setdefault(i // N, []).append(f"UAV {i % N}: {why}")
        x = x.reshape(E, N, 12)
        self.x = np.where(diverged[:, None, None], x_before, x)
        self.t += 1
        self._measure()

        parts = self._reward_parts()
        reward = sum(parts.values())
        self.worst = np.minimum(self.worst, reward)  # per UAV, the worst step reward of the episode so far
        contact = (self.obs_dist <= 0).any(axis=-1)
        self.contact_seen |= contact.any(axis=-1)

        # Events that end the flight of all UAVs, and the UAVs that caused them (all on divergence).
        ground = self.pos[..., 2] <= 0
        close = np.triu(self.pair < s.min_separation, 1)
        collided = close.any(axis=-1) | close.any(axis=-2)
        is_ground = ~diverged & ground.any(axis=-1)
        is_pair = ~diverged & ~is_ground & collided.any(axis=-1)
        crashed = diverged | is_ground | is_pair
        is_contact = ~crashed & contact.any(axis=-1) if s.obstacle_contact_ends else np.zeros(E, dtype=bool)
        ended = crashed | is_contact
        culprit = np.where(
            (diverged | ~ended)[:, None],
            True,
            np.where(is_ground[:, None], ground, np.where(is_pair[:, None], collided, contact)),
        )
        # termination "own": only the culprits terminate and pay; the episode is cut for the others
        term = ended[:, None] & (culprit if s.termination == "own" else np.ones((E, N), dtype=bool))
        over = self.t >= s.episode_steps
        trunc = (~ended & over)[:, None] | (ended[:, None] & ~term)
        terminal = np.zeros((E, N))
        if ended.any():
            self.crashed |= crashed
            if rc.variant == "mission":  # more than the worst possible rest of the episode costs
                cost = rc.mission.terminal_cost(s.obstacle_contact_ends, s.episode_steps + 1 - self.t)
                terminal = np.where(term, -cost[:, None], 0.0)
            elif rc.crash_penalty_steps:
                # the episode's worst step reward, not the crash step's (which may be its best)
                remaining = (s.episode_steps - self.t)[:, None]
                terminal = np.where(term, remaining * (self.worst + rc.alpha_o * rc.contact_penalty / rc.K), 0.0)
        parts["terminal"] = terminal
        reward = reward + terminal
        self._accumulate_metrics(slice(None))
        done = ended | over
        reasons = [None] * E
        for e in np.nonzero(ended)[0]:
            reasons[e] = self._reason(e, diverged, detail, is_ground, ground, is_pair, close, contact)
        if self.priors is not None:
            plan = ~done | s.observation.prior_command  # before the observation, which may hold the command
            self._plan_prior(np.nonzero(plan)[0])
        return Transition(
            reward=reward,
            parts=parts,
            terminated=term,
            truncated=trunc,
            done=done,
            command=cmds,
            contact=contact,
            reasons=reasons,
            metrics=self.episode_metrics(alive=~ended),
        )

    def _reason(self, e, diverged, detail, is_ground, ground, is_pair, close, contact) -> str:
        if diverged[e]:
            return f"simulation diverged at t={self.t[e] * self.scenario.agent_step:.2f} s: " + "; ".join(detail[e])
        if is_ground[e]:
            return f"ground contact: UAV {np.nonzero(ground[e])[0].tolist()}"
        if is_pair[e]:
            i, j = np.argwhere(close[e])[0]
            return (
                f"UAVs {i} and {j} collided ({self.pair[e, i, j]:.1f} m < min_separation "
                f"{self.scenario.min_separation} m)"
            )
        return f"obstacle contact: UAV {np.nonzero(contact[e])[0].tolist()}"

    def _commands(self, actions) -> np.ndarray:
        cmds = np.minimum(np.maximum(actions, self.action_space.low), self.action_space.high)
        if self.priors is not None:
            a = self.scenario.action
            if a.residual_clearance and self.M:
                fade = np.clip(self.obs_dist.min(axis=-1, keepdims=True) / a.residual_clearance, 0.0, 1.0)
                if a.residual_clearance_fades == "opposing":
                    fade = np.where(cmds * self.prior_command < 0, fade, 1.0)
                cmds = cmds * fade
            cmds = cmds + self.prior_command
        return np.minimum(np.maximum(cmds, ACTION_LOW), ACTION_HIGH)

    # -- measurements -------------------------------------------------------------------------
    def _measure(self):
        x = self.x
        self.pos = x[..., 0:3]
        self.V = np.sqrt((x[..., 3:6] ** 2).sum(axis=-1)) if self.air.calm else self._airspeed(x)
        self.vel = inertial_velocity(x)  # [north, east, up]: the obstacle sensor's and proximity's course
        self.pair = rewards.pair_distances(self.pos)
        self.obs_dist = rewards.obstacle_distances(self.pos, self.obstacles, self.scenario.obstacle_radius)

    def _airspeed(self, x) -> np.ndarray:
        """|V_a| of the states kept against the air of the last frame (as UAVBackend.airspeed)."""
        x = x.reshape(-1, 12)
        V = np.linalg.norm(x[:, 3:6] - ned_to_body(x[:, 6], x[:, 7], x[:, 8], self.uav.air), axis=1)
        return V.reshape(self.E, self.N)

    def _accumulate_metrics(self, rows):
        s = self.scenario
        self.metric_sums[rows] += np.stack(
            [
                metrics.e_d(self.pair[rows], s.d_form),
                metrics.e_h(self.pos[rows][..., 2], s.target["h"]),
                metrics.e_v(self.V[rows], s.V_target),
            ],
            axis=-1,
        )

    def _reward_parts(self) -> dict[str, np.ndarray]:
        s, rc = self.scenario, self.reward_cfg
        if rc.variant == "mission":
            near_before, self.near = self.near, self._proximity()
            return rewards.mission(
                self.pos,
                self.V,
                self.slot_positions,
                self.pair,
                self.obs_dist,
                self.near,
                s.target_position,
                s.V_target,
                s.d_form,
                rc.mission,
                near_before,
            )
        if rc.navigation == "schedule":
            ref = rewards.schedule_point(self.start, s.target_position, s.V_target, self.t * s.agent_step)
        else:
            ref = np.broadcast_to(s.target_position, self.pos.shape)
        return rewards.paper(
            self.pos, self.V, self.pair, self.obs_dist, ref, s.target_position, s.V_target, s.d_form, s.d_detection, rc
        )

    def _proximity(self) -> np.ndarray:
        m = self.reward_cfg.mission
        vel = self.vel
        if m.course_speed == "target":
            speed = np.linalg.norm(vel, axis=-1, keepdims=True)
            vel = vel * (self.scenario.V_target / np.maximum(speed, 1e-9))
        ahead = closest_approach(self.pos, vel, self.obstacles, m.lookahead)
        return rewards.proximity(ahead, self.scenario.obstacle_radius, m)

    @property
    def slot_positions(self) -> np.ndarray:
        """(E, N, 3) the UAVs' slots now: a formation of mission_slots that flies along the target
        line at V_target and reaches the target at the episode's end (``slot_schedule: arrive``) or
        leaves level with the team's mean start (``depart``: a team that flies V_target keeps its
        slots); UAVs take the slots nearest their start."""
        s = self.scenario
        c = rewards.slot_centre(self.t * s.agent_step, self.slot_pn0, s.target_position, s.V_target)
        out = np.repeat(c[:, None, :], self.N, axis=1)
        out[..., :2] += self.slot_offsets
        return out

    def episode_metrics(self, alive) -> dict[str, np.ndarray]:
        """Each episode's metrics so far (E,): the paper's E_d, E_h, E_v (eqs. 17-19, summed over
        t = 0 .. T), and its outcome; alive (E,): no UAV lost."""
        s = self.scenario
        # collision: an obstacle contact or a crash (ground, two UAVs, divergence), both also apart.
        return {
            "E_d": self.metric_sums[:, 0].copy(),
            "E_h": self.metric_sums[:, 1].copy(),
            "E_v": self.metric_sums[:, 2].copy(),
            "collision": (self.contact_seen | self.crashed).astype(float),
            "obstacle_contact": self.contact_seen.astype(float),
            "crash": self.crashed.astype(float),
            "success": metrics.success(self.pos, s.target_position, s.success_distance, alive).astype(float),
        }

    # -- observations and state ---------------------------------------------------------------
    def view(self) -> FlightView:
        return FlightView(
            self.x,
            self.vel,
            self.obs_dist,
            self.obstacles,
            self.slot_positions,
            self.t / self.scenario.episode_steps,
            self.prior_command if self.scenario.observation.prior_command else None,
        )

    def observe(self) -> np.ndarray:
        """(E, N, D) float32 observations."""
        return self.observation_layout.observe(self.view())

    def _plan_prior(self, rows) -> None:
        """The baseline's command for the coming step of the episodes `rows`, from its own
        observation (once a step: it keeps a memory of the episode)."""
        if self.prior_command is None:
            self.prior_command = np.zeros((self.E, self.N, 3))
        if not len(rows):
            return
        obs = self.prior_layout.observe(self.view())
        agents = self.possible_agents
        for e in rows:
            cmd = self.priors[e](dict(zip(agents, obs[e], strict=True)))
            self.prior_command[e] = [cmd[a] for a in agents]

    def state(self) -> np.ndarray:
        """(E, S) float32 global states: every UAV's 12 states, the obstacle centres, t / T."""
        s = np.concatenate(
            [
                np.nan_to_num(self.x).reshape(self.E, -1),
                self.obstacles.reshape(self.E, -1),
                (self.t / self.scenario.episode_steps)[:, None],
            ],
            axis=1,
        )
        return np.clip(s, self.state_low, self.state_high).astype(np.float32)
