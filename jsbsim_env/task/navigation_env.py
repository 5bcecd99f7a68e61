"""One UAV flying to a target: the paper's single-UAV task (section 6.2), a Gymnasium env.

control="attitude" (method 2): observation [pn, pe, h, u, v, w], action [theta, phi, delta_t] in
[-0.5, 0.5] x [-0.5, 0.5] x [0, 1] through the attitude autopilot every 0.5 s, reward eq. (13).
control="surface" (method 1): observation the 12 states, action [delta_a, delta_e, delta_r, delta_t]
in [-1, 1]^3 x [0, 1] (the paper's order) held for 0.1 s, 100 steps, reward eq. (11).
The start box, target and V_target are UAV 1's of the scenario; ground contact or divergence ends
the episode with the remaining steps paid at the episode's worst step reward so far (the crash
step's included). Paid at the crash step's reward alone, a crash at the target would lock in the
best reward of the episode: trained on the surfaces, PPO learned to reach the target and then pitch
past the Euler singularity (docs/decisions.md).
The last step's info holds ``episode_metrics``: the UAV reached the target (``success``: its
closest approach, along the track straight between steps, within the scenario's success_distance,
and no crash), ``min_distance`` and ``final_distance``
to it (m), ``crash``, and the paper's E_h and E_v (eqs. 18-19, one UAV).

Options for the clients: ``unit_actions`` (the action space is [-1, 1]^n, mapped affinely onto the
box above), ``unit_observations`` (each value over its natural scale: the target's distance,
V_target, the angles' and rates' ranges), ``reward_scale`` (a factor on the rewards; the per-step
rewards are of the order of the distance to the target in m), ``infos="arrays"`` (the same numeric
keys at reset and at every step: ``jsbsim_env.task.array_infos.navigation_info``), ``render_mode``
"rgb_array" / "human" (a frame of the scene: ``jsbsim_env.task.frame``) or "rerun". The env pickles and
deep-copies on every backend (``jsbsim_env.task.rebuild``), but with "rerun".
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..geometry import closest_approach
from ..simulation.airframe import Airframes
from ..simulation.uav import ENVELOPE, UAV, SimulationDiverged
from ..simulation.wind import Air
from . import metrics, rewards
from .array_infos import navigation_info
from .rebuild import Rebuildable
from .render import RENDER_MODES, RerunRendering
from .scenario import load_scenario
from .step_record import EpisodeStart, StepRecord

CONTROLS = {
    "attitude": {"low": [-0.5, -0.5, 0.0], "high": [0.5, 0.5, 1.0], "step": 0.5, "steps": 50, "obs": 6},
    "surface": {"low": [-1.0, -1.0, -1.0, 0.0], "high": [1.0, 1.0, 1.0, 1.0], "step": 0.1, "steps": 100, "obs": 12},
}


class UAVNavigationEnv(Rebuildable, RerunRendering, gym.Env):
    """One fixed-wing UAV flies to a target: the paper's single-UAV task (section 6.2), registered as
    ``jsbsim_env/UAVNavigation-v0``.

    ## Description
    The UAV starts in UAV 1's start box of the scenario and flies to its target, either through the
    PX4-style attitude autopilot (``control="attitude"``, the paper's method 2) or on the control
    surfaces directly (``control="surface"``, method 1). The scenario's wind and airframe
    randomisation apply as in ``FormationEnv``.

    ## Action space
    ``control="attitude"``: ``Box([-0.5, -0.5, 0], [0.5, 0.5, 1], (3,), float32)``, the pitch and
    bank commands [theta_cmd, phi_cmd] (rad) and the throttle delta_t, held for 0.5 s.
    ``control="surface"``: ``Box([-1, -1, -1, 0], [1, 1, 1, 1], (4,), float32)``, the surfaces
    [delta_a, delta_e, delta_r] (rad) and delta_t in the paper's order, held for 0.1 s. Actions
    outside the box are clipped; a wrong shape or a non-finite action raises ``ValueError``.

    ## Observation space
    A float32 ``Box``: ``control="attitude"`` the inertial position and body-frame ground velocity
    [pn, pe, h, u, v, w] (6,); ``control="surface"`` the 12 states [pn, pe, h, u, v, w, phi,
    theta, psi, p, q, r] (SI, rad). The bounds contain every position the UAV can reach within the
    episode and the envelope's airspeed and rates.

    ## Rewards
    Method 2: eq. (13), ``rewards.single_attitude`` (distance to the target, altitude and airspeed
    errors weighted by ``reward.eta_h`` and ``reward.eta_v``); method 1: eq. (11),
    ``rewards.single_surface``. Both are times ``reward_scale``. A crash adds the remaining steps
    paid at the episode's worst step reward so far (``info["terminal_reward"]``), so that crashing
    never locks in a good reward (``docs/decisions.md``).

    ## Starting state
    The 12 states uniform in the scenario's ``initial_box(0)`` (UAV 1's box with ``common_box``),
    carried by the steady wind when there is one; then the gusts and the airframe factors.

    ## Episode end
    Termination on ground contact or a diverged simulation (``info["termination"]`` names it);
    truncation after ``episode_steps`` (50 steps of 0.5 s for method 2, 100 of 0.1 s for method 1).
    The last step's info holds ``episode_metrics``: ``success`` (the closest approach, along the
    track straight between steps, within ``success_distance``, and no crash), ``min_distance``,
    ``final_distance`` (m), ``crash``, E_h and E_v (eqs. 18-19, one UAV).

    ## Arguments
    ``control``: "attitude" or "surface"; ``config``: None (the paper's scenario), a YAML path, the
    name of a shipped scenario, a dict or a Scenario; ``backend``: "jsbsim", "ode" or "ode_numba";
    ``render_mode``: None, "rerun" (episodes recorded to ``recording``, as ``FormationEnv``'s),
    "rgb_array" or "human" (a matplotlib frame of the scene); ``episode_steps``: the episode length
    in steps (default per control); ``reward_scale``: a factor on every reward; ``unit_actions``:
    actions in [-1, 1] mapped onto the box above; ``unit_observations``: each observation over its
    natural scale; ``infos``: "rich" (dicts, as above) or "arrays" (the same numeric keys at every
    step, for array clients: docs/clients.md); ``**overrides``: scenario keys.
    """

    metadata = {"render_modes": RENDER_MODES, "render_fps": 2}  # agent steps of 0.5 s (method 2)

    def __init__(
        self,
        control: str = "attitude",
        config=None,
        backend: str | None = None,
        render_mode: str | None = None,
        recording=None,
        episode_steps: int | None = None,
        reward_scale: float = 1.0,
        unit_actions: bool = False,
        infos: str = "rich",
        unit_observations: bool = False,
        **overrides,
    ):
        if control not in CONTROLS:
            raise ValueError(f"control must be one of {sorted(CONTROLS)}, got {control!r}")
        if infos not in ("rich", "arrays"):
            raise ValueError(f"infos must be 'rich' or 'arrays', got {infos!r}")
        if backend is not None:
            overrides["backend"] = backend
        self.scenario = load_scenario(config, **overrides)
        self._remember(
            dict(
                control=control,
                config=self.scenario,
                render_mode=render_mode,
                recording=recording,
                episode_steps=episode_steps,
                reward_scale=reward_scale,
                unit_actions=unit_actions,
                infos=infos,
                unit_observations=unit_observations,
            )
        )
        self.info_format = infos
        self.unit_actions = bool(unit_actions)
        self.control = control
        c = CONTROLS[control]
        self.agent_step = c["step"]
        self.episode_steps = episode_steps or c["steps"]
        self.reward_scale = float(reward_scale)
        s = self.scenario
        self.uav = UAV(backend=s.backend, aircraft=s.aircraft, sim_hz=s.sim_hz, gains=s.autopilot)
        self.air = Air(s.wind, s.V_target, 1.0 / s.sim_hz)
        self.airframes = Airframes(s.randomize)
        self.airframe = None  # the episode's factors on airframe.SCALED, (1, 7); None: the book's
        self._box = spaces.Box(np.array(c["low"], np.float32), np.array(c["high"], np.float32), dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, self._box.shape, dtype=np.float32) if self.unit_actions else self._box
        self.metadata = {**type(self).metadata, "render_fps": 1.0 / self.agent_step}
        lo, hi = s.initial_box(0)
        reach = self.episode_steps * self.agent_step * ENVELOPE["airspeed_max"]
        P = float(max(np.abs(lo[:2]).max(), np.abs(hi[:2]).max(), abs(s.target["pn"]), abs(s.target["pe"])) + reach)
        H = float(max(hi[2], s.target["h"]) + reach)
        Vm, Rm = ENVELOPE["airspeed_max"], ENVELOPE["rate_max"]
        low = [-P, -P, -1.0, -Vm, -Vm, -Vm] + [-np.pi, -np.pi / 2, -np.pi, -Rm, -Rm, -Rm]
        high = [P, P, H, Vm, Vm, Vm] + [np.pi, np.pi / 2, np.pi, Rm, Rm, Rm]
        n = c["obs"]
        self._obs_box = spaces.Box(np.array(low[:n], np.float32), np.array(high[:n], np.float32), dtype=np.float32)
        # unit_observations: each value over its natural scale (the target's distance, V_target, the
        # angles' and rates' ranges), so that the stock clients' networks see values of the order of 1
        L = max(float(np.linalg.norm(s.target_position)), 1.0)
        scale = np.array([L, L, L, s.V_target, s.V_target, s.V_target, np.pi, np.pi / 2, np.pi, Rm, Rm, Rm])[:n]
        self._obs_scale = scale.astype(np.float32) if unit_observations else np.ones(n, np.float32)
        self.observation_space = spaces.Box(
            self._obs_box.low / self._obs_scale, self._obs_box.high / self._obs_scale, dtype=np.float32
        )
        self._init_rendering(render_mode, recording)

    @property
    def uav_states(self) -> np.ndarray:
        return self._x[None].copy()

    def _obs(self):
        x = self._x if np.isfinite(self._x).all() else np.nan_to_num(self._x)
        o = x[: self._obs_box.shape[0]]
        o = np.clip(o, self._obs_box.low, self._obs_box.high).astype(np.float32) / self._obs_scale
        return np.clip(o, self.observation_space.low, self.observation_space.high)

    # the generator, for jsbsim_env.task.rebuild
    def _get_rng(self):
        return self._np_random

    def _set_rng(self, rng) -> None:
        self._np_random = rng

    def _scene(self):
        return self.uav_states, np.zeros((0, 3)), self.t * self.agent_step

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self._episode_begins(self.np_random, options)
        x0 = self.np_random.uniform(*self.scenario.initial_box(0))
        frames = round(self.episode_steps * self.agent_step * self.scenario.sim_hz)
        self._x = self.air.reset(self.uav, x0, self.air.draw(self.np_random, 1, frames))
        self.airframe = self.airframes.reset(self.uav, self.np_random)
        self.t = 0
        self._metric_sums = np.zeros(2)
        self._worst = np.inf  # the worst step reward of the episode so far
        self._track_metrics()
        if self.recorder is not None:
            self.recorder.reset(
                EpisodeStart.of(
                    self.scenario, ["uav_0"], self.uav_states, np.zeros((0, 3)), dt=self.agent_step, air=self.uav.air
                )
            )
        return self._obs(), (navigation_info() if self.info_format == "arrays" else {})

    def _track_metrics(self) -> None:
        s, x = self.scenario, self._x
        self._distance = float(np.linalg.norm(x[0:3] - s.target_position))
        if self.t == 0:
            self._min_distance = self._distance
        else:  # along the track, straight between steps: 0.5 s steps would miss up to 10 m of a pass
            seg = closest_approach(self._pos[None], (x[0:3] - self._pos)[None], s.target_position[None], 1.0)
            self._min_distance = min(self._min_distance, float(seg[0, 0]))
        self._pos = x[0:3].copy()
        self._metric_sums += (
            metrics.e_h(x[2:3], s.target["h"]),
            metrics.e_v(np.array([self._airspeed(x)]), s.V_target),
        )

    def _airspeed(self, x) -> float:
        return np.linalg.norm(x[3:6]) if self.air.calm else float(self.uav.airspeed)

    def episode_metrics(self, crashed: bool) -> dict:
        E_h, E_v = self._metric_sums
        return {
            "success": float(self._min_distance <= self.scenario.success_distance and not crashed),
            "min_distance": self._min_distance,
            "final_distance": self._distance,
            "crash": float(crashed),
            "E_h": float(E_h),
            "E_v": float(E_v),
        }

    def _reward(self, x):
        s = self.scenario
        pos, V = x[None, 0:3], self._airspeed(x)
        if self.control == "attitude":
            r = rewards.single_attitude(pos, V, s.target_position, s.V_target, s.reward.eta_h, s.reward.eta_v)
        else:
            r = rewards.single_surface(x[None], s.target_position, s.V_target, s.reward.eta_v)
        return float(r[0]) * self.reward_scale

    def step(self, action):
        a = np.asarray(action, dtype=float)
        if a.shape != self.action_space.shape:
            raise ValueError(f"action must have shape {self.action_space.shape}, got {a.shape}")
        if not np.isfinite(a).all():
            raise ValueError(f"action must be finite, got {a.tolist()}")
        if self.unit_actions:
            box = self._box
            a = box.low + (np.clip(a, -1.0, 1.0) + 1.0) * 0.5 * (box.high - box.low)
        a = np.clip(a, self._box.low, self._box.high)
        reason = None
        try:
            if self.control == "attitude":
                self._x = self.uav.step_attitude(a, seconds=self.agent_step)
            else:  # the paper's [da, de, dr, dt] -> the UAV's [de, da, dr, dt]
                self._x = self.uav.step_surfaces(a[[1, 0, 2, 3]], seconds=self.agent_step)
        except SimulationDiverged as exc:
            reason = exc.reason
        self.t += 1
        if reason is None and self._x[2] <= 0:
            reason = "ground contact"
        reward = self._reward(self._x)
        terminated = reason is not None
        truncated = not terminated and self.t >= self.episode_steps
        info = {"termination": reason}
        self._track_metrics()  # on a divergence, of the last valid state (the backend keeps it)
        if terminated or truncated:
            info["episode_metrics"] = self.episode_metrics(crashed=terminated)
        self._worst = min(self._worst, reward)
        if terminated:  # the remaining steps at the episode's worst step reward (see the module docstring)
            info["terminal_reward"] = (self.episode_steps - self.t) * self._worst
            reward += info["terminal_reward"]
        if self.recorder is not None:
            cmds = a[None] if self.control == "attitude" else np.array([[np.nan, np.nan, a[3]]])
            parts = {"single": np.array([reward])}
            self.recorder.step(
                StepRecord(
                    self.t,
                    self.uav_states,
                    cmds,
                    np.array([reward]),
                    parts,
                    np.zeros(1, bool),
                    reason,
                    terminated or truncated,
                    self.uav.air,
                )
            )
        self._episode_step(action)
        if self.info_format == "arrays":
            info = navigation_info(info.get("terminal_reward", 0.0), info.get("episode_metrics"))
        return self._obs(), reward, terminated, truncated, info
