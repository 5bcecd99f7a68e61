"""E formation episodes stepped as arrays: a Gymnasium vector env over the task core."""

from __future__ import annotations

import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv

from .core import FormationTask
from .scenario import Scenario, load_scenario


class FormationVecEnv(VectorEnv):
    """E episodes of the formation task (``FormationEnv``'s, from the same core), N UAVs each.

    ## Description
    A Gymnasium ``VectorEnv`` whose arrays carry an episode axis E and a UAV axis N: one call
    steps every UAV of every episode, which is what a trainer collects from (``majppo.vector``;
    ``train.num_envs`` episodes a worker). Sub-episode k reset with seed s flies what
    ``FormationEnv`` reset with s flies, bit for bit, on every backend.

    ## Action space
    ``Box((E, N, 3), float32)``: per episode and UAV the attitude command [theta_cmd, phi_cmd,
    delta_t] (or its correction with ``action.prior: scripted``), as ``FormationEnv``'s per agent
    (``single_action_space``: one UAV's).

    ## Observation space
    ``Box((E, N, D), float32)``: ``FormationEnv``'s observation of every UAV of every episode
    (``single_observation_space``: one UAV's; ``observation_layout.slices`` names its blocks).
    ``state()``: (E, S) the global states.

    ## Rewards
    (E, N): ``FormationEnv``'s; ``infos["reward_components"]`` holds its terms, each (E, N).

    ## Starting state
    ``reset(seed=s)`` seeds sub-episode k with s + k (a list of E seeds: one each), and it then
    flies what ``FormationEnv`` reset with that seed flies, bit for bit; ``seed=None`` draws on.
    ``options={"reset_mask": mask}`` resets only the sub-episodes of the (E,) mask.

    ## Episode end
    Terminations and truncations (E, N) as ``FormationEnv``'s; every UAV of an episode ends at the
    same step (the UAVs that do not terminate are truncated), so an agent is never lost mid-episode
    and ``infos["alive"]`` (E, N) stays true. A finished episode resets in the same step
    (``autoreset_mode: SAME_STEP``): the returned observation is the new episode's, the finished
    one's last is ``infos["final_obs"]`` and its global state ``infos["final_state"]``, its metrics
    ``infos["episode_metrics"]`` (metric -> (E,)) and why it ended ``infos["termination"]``, all
    valid where ``infos["_final_obs"]`` (E,) is true; those keys come on steps where an episode ended.

    ## Arguments
    ``config``, ``backend``, ``unit_actions``, ``reward_scale`` and ``**overrides`` as
    ``FormationEnv``'s; ``num_envs``: E. JSBSim runs
    E x N FDMs in this process; the compiled reference model (``backend="ode_numba"``) steps all
    of them in one kernel call.
    """

    metadata = {"autoreset_mode": AutoresetMode.SAME_STEP, "render_modes": []}

    def __init__(
        self,
        config=None,
        num_envs: int = 1,
        backend: str | None = None,
        unit_actions: bool = False,
        reward_scale: float = 1.0,
        **overrides,
    ):
        if backend is not None:
            overrides["backend"] = backend
        self.scenario: Scenario = load_scenario(config, **overrides)
        self.task = FormationTask(self.scenario, num_envs)
        self.num_envs = E = num_envs
        self.possible_agents = list(self.task.possible_agents)
        self.observation_layout = self.task.observation_layout
        self.single_observation_space = self.observation_layout.space
        self.single_action_space = self.task.action_space
        N, D = self.task.N, self.observation_layout.size
        obs, act, st = self.single_observation_space, self.single_action_space, self.task.state_space
        self.observation_space = spaces.Box(
            np.broadcast_to(obs.low, (E, N, D)), np.broadcast_to(obs.high, (E, N, D)), dtype=np.float32
        )
        self.unit_actions, self.reward_scale = bool(unit_actions), float(reward_scale)
        self._box_low, self._box_span = act.low.astype(float), (act.high - act.low).astype(float)
        if self.unit_actions:  # the clients' [-1, 1], onto the task's box (as FormationEnv's)
            self.single_action_space = act = spaces.Box(-1.0, 1.0, act.shape, dtype=np.float32)
        self.action_space = spaces.Box(
            np.broadcast_to(act.low, (E, N, 3)), np.broadcast_to(act.high, (E, N, 3)), dtype=np.float32
        )
        self.state_space = spaces.Box(
            np.broadcast_to(st.low, (E,) + st.shape), np.broadcast_to(st.high, (E,) + st.shape), dtype=np.float32
        )
        self.render_mode = None
        self._rngs = [np.random.default_rng() for _ in range(E)]
        self._began = False

    def reset(self, *, seed=None, options=None):
        E = self.num_envs
        if seed is not None:
            seeds = [seed + k for k in range(E)] if isinstance(seed, (int, np.integer)) else list(seed)
            if len(seeds) != E or not all(isinstance(v, (int, np.integer)) for v in seeds):
                raise ValueError(f"seed must be an int or a list of {E} ints, got {seed!r}")
        mask = np.ones(E, dtype=bool)
        if options and "reset_mask" in options:
            mask = np.asarray(options["reset_mask"])
            if mask.shape != (E,) or mask.dtype != bool:
                raise ValueError(f"options['reset_mask'] must be a bool array of shape ({E},), got {mask!r}")
        elif options:
            raise ValueError(f"options: unknown key(s) {sorted(options)}; known: ['reset_mask']")
        if not self._began and not mask.all():
            raise ValueError("options['reset_mask']: the first reset starts every sub-episode")
        if seed is not None:  # the sub-episodes left running keep their generators
            for e in np.nonzero(mask)[0]:
                self._rngs[e] = np.random.default_rng(int(seeds[e]))
        self._reset_rows(np.nonzero(mask)[0])
        self._began = True
        return self.task.observe(), self._infos()

    def _reset_rows(self, rows) -> None:
        self.task.reset(rows, [self._rngs[e] for e in rows])

    def step(self, actions):
        if not self._began:
            raise RuntimeError("call reset() before step()")
        a = np.asarray(actions, dtype=float)
        shape = self.action_space.shape
        if a.shape != shape:
            raise ValueError(f"actions must have shape {shape} (episodes, UAVs, [theta, phi, delta_t]), got {a.shape}")
        if not np.isfinite(a).all():
            bad = np.argwhere(~np.isfinite(a))[0].tolist()
            raise ValueError(f"actions must be finite, got {a[tuple(bad)]} at {bad}")
        if self.unit_actions:
            a = self._box_low + (np.clip(a, -1.0, 1.0) + 1.0) * 0.5 * self._box_span
        task = self.task
        tr = task.step(a)
        infos = self._infos(tr)
        done = np.nonzero(tr.done)[0]
        if len(done):
            infos["final_obs"] = task.observe()
            infos["final_state"] = task.state()
            infos["_final_obs"] = tr.done.copy()
            infos["episode_metrics"] = tr.metrics
            infos["termination"] = np.array(tr.reasons, dtype=object)
            self._reset_rows(done)
        return task.observe(), tr.reward * self.reward_scale, tr.terminated, tr.truncated, infos

    def _infos(self, tr=None) -> dict:
        task, E, N = self.task, self.num_envs, self.task.N
        nearest = task.obs_dist.min(axis=-1) if task.M else np.full((E, N), np.inf)
        infos = {"nearest_obstacle": nearest, "alive": np.ones((E, N), dtype=bool)}
        if tr is not None:
            infos.update(reward_components=tr.parts, command=tr.command, obstacle_contact=tr.contact)
        return infos

    def state(self) -> np.ndarray:
        """(E, S) float32 global states (``FormationEnv.state``)."""
        return self.task.state()

    @property
    def uav_states(self) -> np.ndarray:
        """(E, N, 12) states of the UAVs, SI and rad."""
        return self.task.x.copy()

    def close(self, **kwargs):
        self.closed = True
