"""A small, fast, pure-numpy cooperative formation task following the env contract of the trainer.

N agents on a plane must reach the target line x = x_target while keeping distance d_form to each
other. It mirrors the real task's interface (PettingZoo ParallelEnv, float32 Boxes, 3 actions with
the last one a [0, 1] "throttle", global ``state()``, fixed episode length ending in truncation,
``episode_metrics`` at the last step) so the trainer is tested and benchmarked without JSBSim.

Dynamics: velocity_i = v_max * throttle_i * (a_x, a_y) / 0.5 (actions a in [-0.5, 0.5]).
Reward of agent i: -(|x_i - x_target| + alpha_f * mean_j ||p_i - p_j|| - d_form|) * reward_scale.
Two agents closer than min_sep terminate the episode for all; every agent then pays the rest of the
episode at the crash step's rate plus crash_penalty, so crashing never pays.

``busy_us`` spins that many microseconds per step, to emulate a costlier simulator in benchmarks.

Fault injection for the trainer's tests: ``fail_mode`` in {"raise", "exit", "hang"} at step
``fail_at_step`` (``fail_on_init=True`` raises in the constructor); only in episodes reset with a
seed in [``fail_min_seed``, ``fail_max_seed``] (null: no upper bound); with ``fail_once_file`` set,
only the first env (in any process) to get there fails, and it creates that file so that no other
env fails after it.
"""

from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np
import yaml
from gymnasium import spaces
from pettingzoo.utils.env import ParallelEnv

DEFAULTS = dict(
    n_agents=3,
    episode_len=20,
    d_form=1.0,
    x_target=4.0,
    v_max=0.4,
    min_sep=0.15,
    alpha_f=0.5,
    reward_scale=0.1,
    crash_penalty=1.0,
    init_spacing=1.6,
    success_tol=0.3,
    fail_mode=None,
    fail_at_step=3,
    fail_on_init=False,
    fail_min_seed=0,
    fail_max_seed=None,
    fail_once_file=None,
    busy_us=0.0,
)
COUNTS = {"n_agents": 1, "episode_len": 1, "fail_at_step": 0, "fail_min_seed": 0}  # integers, their least value
FAIL_MODES = (None, "raise", "exit", "hang")


def _check(k: str, v):
    """A parameter of the type of its default (a ValueError naming it): YAML reads 1e9 as a string."""
    import math

    d = DEFAULTS[k]
    if k in COUNTS or k == "fail_max_seed":
        if v is None and k == "fail_max_seed":
            return
        if isinstance(v, bool) or not isinstance(v, int) or v < COUNTS.get(k, 0):
            raise ValueError(f"ToyFormationEnv: {k} must be an integer >= {COUNTS.get(k, 0)}, got {v!r}")
    elif isinstance(d, bool):
        if not isinstance(v, bool):
            raise ValueError(f"ToyFormationEnv: {k} must be true or false, got {v!r}")
    elif isinstance(d, float):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise ValueError(f"ToyFormationEnv: {k} must be a finite number, got {v!r}")
    elif k == "fail_mode" and v not in FAIL_MODES:
        raise ValueError(f"ToyFormationEnv: fail_mode must be one of {FAIL_MODES}, got {v!r}")
    elif k == "fail_once_file" and not (v is None or isinstance(v, str)):
        raise ValueError(f"ToyFormationEnv: fail_once_file must be a path or null, got {v!r}")


class ToyFormationEnv(ParallelEnv):
    metadata = {"name": "toy_formation_v0", "render_modes": []}

    def __init__(self, config=None, backend: str = "numpy", render_mode=None, **overrides):
        params = dict(DEFAULTS)
        if isinstance(config, (str, Path)):
            with open(config) as f:
                config = yaml.safe_load(f) or {}
        if not isinstance(config or {}, dict):
            raise ValueError(f"ToyFormationEnv: config must be a mapping of parameters, got {config!r:.80}")
        for src in (config or {}), overrides:
            for k, v in src.items():
                if k not in DEFAULTS:
                    raise ValueError(f"ToyFormationEnv: unknown parameter {k!r}; known: {', '.join(DEFAULTS)}")
                _check(k, v)
                params[k] = v
        if backend not in ("numpy",):
            raise ValueError(f"ToyFormationEnv: unknown backend {backend!r} (only 'numpy')")
        if params["fail_on_init"]:
            raise RuntimeError("ToyFormationEnv: injected failure in the constructor (fail_on_init)")
        self.p = params
        self.render_mode = render_mode
        n = int(params["n_agents"])
        self.possible_agents = [f"agent_{i}" for i in range(n)]
        self.agents = []
        obs_dim = 2 + 2 * (n - 1) + 1
        self._obs_space = spaces.Box(-np.inf, np.inf, (obs_dim,), np.float32)
        self._act_space = spaces.Box(
            np.array([-0.5, -0.5, 0.0], np.float32), np.array([0.5, 0.5, 1.0], np.float32), dtype=np.float32
        )
        self.state_space = spaces.Box(-np.inf, np.inf, (2 * n + 1,), np.float32)
        self._rng = np.random.default_rng()
        self.pos = np.zeros((n, 2))
        self.t = 0
        self._seed = None

    def observation_space(self, agent):
        return self._obs_space

    def action_space(self, agent):
        return self._act_space

    # -- helpers
    def _pair_dist(self) -> np.ndarray:
        diff = self.pos[:, None, :] - self.pos[None, :, :]
        return np.linalg.norm(diff, axis=-1)

    def _obs(self) -> dict:
        tf = self.t / self.p["episode_len"]
        out = {}
        for i, a in enumerate(self.possible_agents):
            rel = np.delete(self.pos - self.pos[i], i, axis=0).ravel()
            out[a] = np.concatenate([self.pos[i], rel, [tf]]).astype(np.float32)
        return out

    def _may_fail(self) -> bool:
        lo, hi = self.p["fail_min_seed"], self.p["fail_max_seed"]
        if self._seed is not None and (self._seed < lo or (hi is not None and self._seed > hi)):
            return False
        if self.p["fail_once_file"]:
            try:  # atomic: exactly one env anywhere gets to fail
                os.close(os.open(self.p["fail_once_file"], os.O_CREAT | os.O_EXCL | os.O_WRONLY))
            except FileExistsError:
                return False
        return True

    def state(self) -> np.ndarray:
        return np.concatenate([self.pos.ravel(), [self.t / self.p["episode_len"]]]).astype(np.float32)

    def reset(self, seed=None, options=None):
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        self._seed = seed
        n, p = len(self.possible_agents), self.p
        self.pos = np.stack(
            [
                self._rng.uniform(-0.5, 0.5, n),
                (np.arange(n) - (n - 1) / 2) * p["init_spacing"] + self._rng.uniform(-0.3, 0.3, n),
            ],
            1,
        )
        self.t = 0
        self.agents = list(self.possible_agents)
        self._E_d = self._E_x = 0.0
        return self._obs(), {a: {} for a in self.agents}

    def step(self, actions):
        p, n = self.p, len(self.possible_agents)
        if p["fail_mode"] and self.t + 1 >= p["fail_at_step"] and self._may_fail():
            if p["fail_mode"] == "raise":
                raise RuntimeError("ToyFormationEnv: injected failure in step (fail_mode=raise)")
            if p["fail_mode"] == "exit":
                os._exit(3)
            if p["fail_mode"] == "hang":
                time.sleep(3600)
        if p["busy_us"]:
            until = time.perf_counter() + p["busy_us"] * 1e-6
            while time.perf_counter() < until:
                pass
        a = np.stack([np.asarray(actions[ag], np.float64) for ag in self.possible_agents])
        a = np.clip(a, self._act_space.low, self._act_space.high)
        self.pos = self.pos + p["v_max"] * a[:, 2:3] * a[:, :2] / 0.5
        self.t += 1
        d = self._pair_dist()
        off = np.abs(d - p["d_form"])
        np.fill_diagonal(off, 0.0)
        form_i = off.sum(1) / max(n - 1, 1)
        x_err = np.abs(self.pos[:, 0] - p["x_target"])
        r = -(x_err + p["alpha_f"] * form_i) * p["reward_scale"]
        parts = {"target": -x_err * p["reward_scale"], "formation": -p["alpha_f"] * form_i * p["reward_scale"]}
        iu = np.triu_indices(n, 1)
        self._E_d += float(off[iu].mean()) if n > 1 else 0.0
        self._E_x += float(x_err.mean())
        collided = n > 1 and bool((d[iu] < p["min_sep"]).any())
        truncated = self.t >= p["episode_len"] and not collided
        parts["terminal"] = np.zeros(n)
        if collided:  # pay the remaining steps at the crash step's rate, plus a penalty
            step_r, r = r, r * (1 + p["episode_len"] - self.t) - p["crash_penalty"]
            parts["terminal"] = r - step_r
        obs = self._obs()
        rewards = {ag: float(r[i]) for i, ag in enumerate(self.possible_agents)}
        terms = {ag: collided for ag in self.possible_agents}
        truncs = {ag: truncated for ag in self.possible_agents}
        infos = {
            ag: {"reward_components": {k: float(v[i]) for k, v in parts.items()}}
            for i, ag in enumerate(self.possible_agents)
        }
        if collided or truncated:
            m = dict(
                E_d=self._E_d,
                E_x=self._E_x,
                collision=float(collided),
                success=float((not collided) and bool((x_err < p["success_tol"]).all())),
            )
            for ag in self.possible_agents:
                infos[ag].update(episode_metrics=dict(m), reason="collision" if collided else "time")
            self.agents = []
        return obs, rewards, terms, truncs, infos


def make_toy(config=None, backend: str = "numpy", **overrides) -> ToyFormationEnv:
    return ToyFormationEnv(config=config, backend=backend, **overrides)
