"""N fixed-wing UAVs flying in formation through M spherical obstacles: a PettingZoo ParallelEnv.

The shell of one episode over the task core (``jsbsim_env.task.core.FormationTask`` at E = 1),
in dicts per agent; ``jsbsim_env.FormationVecEnv`` is the shell of E episodes over the same core.
"""

from __future__ import annotations

import numpy as np
from pettingzoo import ParallelEnv

from .render import RerunRendering
from .scenario import Scenario, load_scenario
from .step_record import EpisodeStart, StepRecord
from .task.core import ACTION_HIGH, ACTION_LOW, FormationTask
from .task.vector_env import FormationVecEnv

__all__ = ["ACTION_HIGH", "ACTION_LOW", "FormationEnv"]


class FormationEnv(RerunRendering, ParallelEnv):
    """N fixed-wing UAVs fly in formation to a target through M spherical obstacles (the paper's
    task, sections 6.3 and 7.2, with its values as defaults: ``scenario.Scenario``).

    ## Action space
    Per agent ``Box([-0.5, -0.5, 0], [0.5, 0.5, 1], (3,), float32)``: the pitch and bank commands
    [theta_cmd, phi_cmd] (rad) and the throttle delta_t to the attitude autopilot, held for one
    agent step (0.5 s). With ``action.prior: scripted`` the action is a correction to the scripted
    baseline's command, bounded by ``action.residual``; the sum is clipped to the command box.

    ## Observation space
    Per agent a float32 ``Box`` of ``observation_layout.size`` values, named blocks in
    ``observation_layout.slices``: the paper's own [pn, pe, h, u, v, w], the other UAVs' [pn, pe,
    h] and the ranges to the obstacle surfaces clipped at d_detection, plus the optional blocks of
    ``observation:`` (``jsbsim_env.observation``). ``state()``: the global state of centralised
    critics (every UAV's 12 states, the obstacle centres, t / T).

    ## Rewards
    ``reward.variant``: ``paper`` (eq. 16: navigation, formation and obstacle terms), ``tracking``
    (the paper's, measured from a schedule point, with a costly contact) or ``mission`` (bounded
    costs on slot, formation, altitude, speed and obstacle proximity; ``jsbsim_env.rewards``). The
    terms are in ``infos[agent]["reward_components"]``, a crash's terminal cost under ``terminal``.

    ## Starting state
    Each UAV uniform in its box of ``uav_boxes`` and ``common_box``, the obstacles uniform in
    ``obstacle_box``; then the gusts and the airframe factors when the scenario has them.

    ## Episode end
    Ground contact, two UAVs closer than ``min_separation``, a diverged simulation, and (with
    ``obstacle_contact_ends``) obstacle contact end the episode for all UAVs, with a terminal cost
    for those that terminate (``termination: team``: all, ``own``: the culprits, the others are
    truncated); ``infos[agent]["termination"]`` says why. Truncation after ``episode_steps``. The
    last step's infos hold ``episode_metrics`` (E_d, E_h, E_v, collision, obstacle_contact,
    crash, success).

    ## Arguments
    ``config``: None (the paper's scenario), a YAML path, the name of a shipped scenario, a dict or
    a Scenario; ``backend``: "jsbsim", "ode" or "ode_numba"; ``render_mode``: None or "rerun"
    (every episode recorded to ``recording``: an .rrd path, a rerun RecordingStream, or None for a
    memory recording); ``**overrides``: scenario keys (``num_uavs=5``, ``reward__variant="tracking"``).
    """

    metadata = {"name": "jsbsim_formation_v0", "render_modes": ["rerun"], "is_parallelizable": True}

    def __init__(
        self, config=None, backend: str | None = None, render_mode: str | None = None, recording=None, **overrides
    ):
        if backend is not None:
            overrides["backend"] = backend
        self.scenario: Scenario = load_scenario(config, **overrides)
        self.task = FormationTask(self.scenario, 1)
        self.possible_agents = list(self.task.possible_agents)
        self.agents: list[str] = []
        self.N, self.M = self.task.N, self.task.M
        self.reward_cfg = self.task.reward_cfg
        self.observation_layout = self.task.observation_layout
        self.state_space = self.task.state_space
        self._observation_space = self.observation_layout.space
        self._action_space = self.task.action_space
        self.np_random = np.random.default_rng()
        self._init_rendering(render_mode, recording)
        self._others = [np.array([j for j in range(self.N) if j != i], dtype=int) for i in range(self.N)]

    @staticmethod
    def vector_env(num_envs: int, config=None, backend: str | None = None, **overrides) -> FormationVecEnv:
        """The vector env of `num_envs` of these episodes (what a trainer steps: majppo.vector)."""
        return FormationVecEnv(config, num_envs=num_envs, backend=backend, **overrides)

    # The stored objects, as PettingZoo asks (the same object on every call); no cache that would
    # keep the env, and its FDMs, alive.
    def observation_space(self, agent):
        return self._observation_space

    def action_space(self, agent):
        return self._action_space

    @property
    def uav(self):
        return self.task.uav

    @property
    def air(self):
        return self.task.air

    @property
    def t(self) -> int:
        return int(self.task.t[0])

    @property
    def obstacles(self) -> np.ndarray:
        """(M, 3) the obstacle centres [pn, pe, h]."""
        return self.task.obstacles[0]

    @property
    def airframe(self) -> np.ndarray | None:
        """(N, 7) the episode's factors on airframe.SCALED; None: the book's."""
        return None if self.task.airframe is None else self.task.airframe[0]

    # -- episode ------------------------------------------------------------------------------
    def reset(self, seed=None, options=None):
        if seed is not None:
            self.np_random = np.random.default_rng(seed)
        task = self.task
        task.reset([0], [self.np_random])
        self.agents = list(self.possible_agents)
        if self.recorder is not None:
            self.recorder.reset(
                EpisodeStart.of(self.scenario, self.possible_agents, self.uav_states, self.obstacles, air=self.uav.air)
            )
        infos = {a: {"distances": self._distance_info(i)} for i, a in enumerate(self.agents)}
        return self._observations(), infos

    def _actions(self, actions) -> np.ndarray:
        if not isinstance(actions, dict):
            raise ValueError(f"actions must be a dict of agent -> action, got {type(actions).__name__}")
        cmds = np.empty((self.N, 3))
        for i, agent in enumerate(self.possible_agents):
            if agent not in actions:
                raise ValueError(f"actions: missing the action of agent {agent!r}")
            try:
                raw = np.asarray(actions[agent])
            except ValueError:  # a ragged list
                raw = np.asarray(None)
            if raw.dtype.kind not in "biuf":  # strings, complex numbers, mappings, objects
                raise ValueError(
                    f"action of {agent!r} must be 3 real numbers [theta, phi, delta_t], got {actions[agent]!r:.80}"
                )
            a = raw.astype(float)
            if a.shape != (3,):
                raise ValueError(f"action of {agent!r} must have shape (3,) [theta, phi, delta_t], got {a.shape}")
            if not np.isfinite(a).all():
                raise ValueError(f"action of {agent!r} must be finite, got {a.tolist()}")
            cmds[i] = a
        extra = sorted(map(repr, set(actions) - set(self.possible_agents)))  # repr: keys of any type
        if extra:
            raise ValueError(f"actions: unknown agent(s) {', '.join(extra)}; agents are {self.possible_agents}")
        return cmds

    def step(self, actions):
        if not self.agents:
            raise RuntimeError("the episode is over: call reset()")
        tr = self.task.step(self._actions(actions)[None])
        reason, done = tr.reasons[0], bool(tr.done[0])
        cmds, parts = tr.command[0], {k: v[0] for k, v in tr.parts.items()}
        obs = self._observations()
        agents = self.agents
        rew = {a: float(tr.reward[0, i]) for i, a in enumerate(agents)}
        infos = {}
        for i, a in enumerate(agents):
            infos[a] = {
                "reward_components": {k: float(v[i]) for k, v in parts.items()},
                "command": cmds[i].copy(),  # [theta, phi, delta_t] flown: the action (plus the prior's), clipped
                "distances": self._distance_info(i),
                "obstacle_contact": bool(tr.contact[0, i]),
                "termination": reason,
            }
        if done:
            em = {k: float(v[0]) for k, v in tr.metrics.items()}
            for a in agents:
                infos[a]["episode_metrics"] = em
            self.agents = []
        terms = {a: bool(tr.terminated[0, i]) for i, a in enumerate(agents)}
        truncs = {a: bool(tr.truncated[0, i]) for i, a in enumerate(agents)}
        if self.recorder is not None:
            self.recorder.step(
                StepRecord(
                    self.t, self.uav_states, cmds, tr.reward[0], parts, tr.contact[0], reason, done, self.uav.air
                )
            )
        return obs, rew, terms, truncs, infos

    @property
    def duration(self) -> float:
        """Episode length in seconds."""
        return self.task.duration

    @property
    def slot_positions(self) -> np.ndarray:
        """(N, 3) the UAVs' slots now (``FormationTask.slot_positions``)."""
        return self.task.slot_positions[0]

    def episode_metrics(self, alive: bool) -> dict:
        return {k: float(v[0]) for k, v in self.task.episode_metrics(np.array([alive])).items()}

    # -- observations and state ---------------------------------------------------------------
    def _observations(self) -> dict:
        return dict(zip(self.possible_agents, self.task.observe()[0], strict=True))

    def _distance_info(self, i: int) -> dict:
        pair, obs_dist = self.task.pair[0], self.task.obs_dist[0]
        return {
            "uavs": pair[i, self._others[i]].copy(),
            "obstacles": obs_dist[i].copy(),
            "nearest_obstacle": float(obs_dist[i].min()) if self.M else float("inf"),
        }

    def state(self) -> np.ndarray:
        return self.task.state()[0]

    @property
    def prior_command(self) -> np.ndarray | None:
        """(N, 3) the scripted baseline's command for the coming step, to which the actions are added
        (``action.prior: scripted``); None without a prior or before the first reset."""
        c = self.task.prior_command
        return None if c is None else c[0].copy()

    @property
    def uav_states(self) -> np.ndarray:
        """(N, 12) states of the UAVs, SI and rad."""
        return self.task.x[0].copy()
