"""N fixed-wing UAVs flying in formation through M spherical obstacles: a PettingZoo ParallelEnv.

The shell of one episode over the task core (``jsbsim_env.task.core.FormationTask`` at E = 1),
in dicts per agent; ``jsbsim_env.FormationVecEnv`` is the shell of E episodes over the same core.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from .array_infos import formation_infos, reward_names
from .core import ACTION_HIGH, ACTION_LOW, FormationTask
from .rebuild import Rebuildable
from .render import RENDER_MODES, RerunRendering
from .scenario import Scenario, load_scenario
from .step_record import EpisodeStart, StepRecord
from .vector_env import FormationVecEnv

__all__ = ["ACTION_HIGH", "ACTION_LOW", "FormationEnv"]


class FormationEnv(Rebuildable, RerunRendering, ParallelEnv):
    """N fixed-wing UAVs fly in formation to a target through M spherical obstacles (the paper's
    task, sections 6.3 and 7.2, with its values as defaults: ``scenario.Scenario``).

    ## Description
    A PettingZoo ``ParallelEnv`` of agents ``uav_0`` ... ``uav_{N-1}``: each UAV is a JSBSim FDM (or
    the reference ODE model) of the Aerosonde under a PX4-style attitude autopilot, and the team
    flies from its start boxes to the target (1 km north by default) in formation at V_target,
    keeping d_form between UAVs and clear of the obstacles. Every scenario key of
    ``configs/scenario/*.yaml`` is an argument (``docs/environments.md``). ``vector_env(E)`` gives E
    of these episodes as one Gymnasium vector env (``FormationVecEnv``).

    ## Action space
    Per agent ``Box([-0.5, -0.5, 0], [0.5, 0.5, 1], (3,), float32)``: the pitch and bank commands
    [theta_cmd, phi_cmd] (rad) and the throttle delta_t to the attitude autopilot, held for one
    agent step (0.5 s). With ``action.prior: scripted`` the action is a correction to the scripted
    baseline's command, bounded by ``action.residual``; the sum is clipped to the command box.

    ## Observation space
    Per agent a float32 ``Box`` of ``observation_layout.size`` values, named blocks in
    ``observation_layout.slices``: the paper's own [pn, pe, h, u, v, w], the other UAVs' [pn, pe,
    h] and the ranges to the obstacle surfaces clipped at d_detection, plus the optional blocks of
    ``observation:`` (``jsbsim_env.task.observation``). ``state()``: the global state of centralised
    critics (every UAV's 12 states, the obstacle centres, t / T).

    ## Rewards
    ``reward.variant``: ``paper`` (eq. 16: navigation, formation and obstacle terms), ``tracking``
    (the paper's, measured from a schedule point, with a costly contact) or ``mission`` (bounded
    costs on slot, formation, altitude, speed and obstacle proximity; ``jsbsim_env.task.rewards``). The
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
    crash, success). Besides, ``infos[agent]`` holds ``command`` (the attitude command flown, after
    the prior and the clipping), ``distances`` (to the other UAVs, to every obstacle surface, the
    nearest) and ``obstacle_contact``.

    ## Arguments
    ``config``: None (the paper's scenario), a YAML path, the name of a shipped scenario, a dict or
    a Scenario; ``backend``: "jsbsim", "ode" or "ode_numba"; ``render_mode``: None, "rerun"
    (every episode recorded to ``recording``: an .rrd path, a rerun RecordingStream, or None for a
    memory recording), "rgb_array" (``render()`` returns a frame) or "human" (a matplotlib window);
    ``infos``: "rich" (the dicts above) or "arrays" (the same keys at reset and at every step, each
    a number or a fixed-shape array, for the array clients: ``jsbsim_env.task.array_infos``);
    ``unit_actions``: the action space is [-1, 1]^3, mapped affinely onto the one above;
    ``reward_scale``: a factor on the rewards (not on the reward components of the infos);
    ``**overrides``: scenario keys (``num_uavs=5``, ``reward__variant="tracking"``).

    The env pickles and deep-copies on every backend (``jsbsim_env.task.rebuild``), but with "rerun".
    """

    metadata = {
        "name": "jsbsim_formation_v0",
        "render_modes": RENDER_MODES,
        "render_fps": 2,  # agent steps of 0.5 s (the scenario's agent_step sets the instance's)
        "is_parallelizable": True,
    }

    def __init__(
        self,
        config=None,
        backend: str | None = None,
        render_mode: str | None = None,
        recording=None,
        infos: str = "rich",
        unit_actions: bool = False,
        reward_scale: float = 1.0,
        **overrides,
    ):
        if infos not in ("rich", "arrays"):
            raise ValueError(f"infos must be 'rich' or 'arrays', got {infos!r}")
        if backend is not None:
            overrides["backend"] = backend
        self.scenario: Scenario = load_scenario(config, **overrides)
        self._remember(
            dict(
                config=self.scenario,
                render_mode=render_mode,
                recording=recording,
                infos=infos,
                unit_actions=unit_actions,
                reward_scale=reward_scale,
            )
        )
        self.info_format = infos
        self.unit_actions = bool(unit_actions)
        self.reward_scale = float(reward_scale)
        self.metadata = {**type(self).metadata, "render_fps": 1.0 / self.scenario.agent_step}
        self.task = FormationTask(self.scenario, 1)
        self.possible_agents = list(self.task.possible_agents)
        self.agents: list[str] = []
        self.N, self.M = self.task.N, self.task.M
        self.reward_cfg = self.task.reward_cfg
        self.observation_layout = self.task.observation_layout
        self.state_space = self.task.state_space
        self._observation_space = self.observation_layout.space
        self._action_space = self.task.action_space
        if self.unit_actions:  # the clients' [-1, 1], onto the task's box
            box = self.task.action_space
            self._action_low, self._action_span = box.low.astype(float), (box.high - box.low).astype(float)
            self._action_space = spaces.Box(-1.0, 1.0, box.shape, dtype=np.float32)
        self._reward_names = reward_names(self.reward_cfg)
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
        """(M, 3) the obstacle centres [pn, pe, h], drawn at reset."""
        if not self.task._began[0]:  # an AttributeError: hasattr() says there are none yet
            raise AttributeError("FormationEnv.obstacles: drawn at reset(); call reset() first")
        return self.task.obstacles[0]

    @property
    def airframe(self) -> np.ndarray | None:
        """(N, 7) the episode's factors on airframe.SCALED; None: the book's."""
        return None if self.task.airframe is None else self.task.airframe[0]

    # -- episode ------------------------------------------------------------------------------
    def reset(self, seed=None, options=None):
        if seed is not None:
            self.np_random = np.random.default_rng(seed)
        self._episode_begins(self.np_random, options)
        task = self.task
        task.reset([0], [self.np_random])
        self.agents = list(self.possible_agents)
        if self.recorder is not None:
            self.recorder.reset(
                EpisodeStart.of(self.scenario, self.possible_agents, self.uav_states, self.obstacles, air=self.uav.air)
            )
        if self.info_format == "arrays":
            infos = dict(zip(self.agents, self._array_infos(), strict=True))
        else:
            infos = {a: {"distances": self._distance_info(i)} for i, a in enumerate(self.agents)}
        return self._observations(), infos

    def _array_infos(self, tr=None) -> list:
        task = self.task
        if tr is None:
            return formation_infos(self._reward_names, task.pair[0], task.obs_dist[0], self._others)
        metrics = {k: v[0] for k, v in tr.metrics.items()} if tr.done[0] else None
        parts = {k: v[0] for k, v in tr.parts.items()}
        names, others = self._reward_names, self._others
        return formation_infos(
            names, task.pair[0], task.obs_dist[0], others, parts, tr.command[0], tr.contact[0], metrics
        )

    # the generator, for jsbsim_env.task.rebuild
    def _get_rng(self):
        return self.np_random

    def _set_rng(self, rng) -> None:
        self.np_random = rng

    def _scene(self):
        return self.uav_states, self.obstacles, self.t * self.scenario.agent_step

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
        if self.unit_actions:
            cmds = self._action_low + (np.clip(cmds, -1.0, 1.0) + 1.0) * 0.5 * self._action_span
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
        rew = {a: float(tr.reward[0, i]) * self.reward_scale for i, a in enumerate(agents)}
        if self.info_format == "arrays":
            infos = dict(zip(agents, self._array_infos(tr), strict=True))
        else:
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
                    infos[a]["episode_metrics"] = {k: float(v[0]) for k, v in tr.metrics.items()}
        if done:
            self.agents = []
        terms = {a: bool(tr.terminated[0, i]) for i, a in enumerate(agents)}
        truncs = {a: bool(tr.truncated[0, i]) for i, a in enumerate(agents)}
        if self.recorder is not None:
            self.recorder.step(
                StepRecord(
                    self.t, self.uav_states, cmds, tr.reward[0], parts, tr.contact[0], reason, done, self.uav.air
                )
            )
        self._episode_step(actions)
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
