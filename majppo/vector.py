"""Vector envs for the rollouts: E episodes as arrays, whatever env a configuration names.

The rollouts step one vector interface (``FormationVecEnv``'s): ``reset(seed=[E seeds])``,
``step(actions (E, N, A))`` -> observations (E, N, D), rewards, terminations, truncations (E, N) and
infos; a finished episode resets in the same step, its last observation in ``infos["final_obs"]``,
its global state in ``infos["final_state"]``, its metrics in ``infos["episode_metrics"]`` (metric ->
(E,)), valid where ``infos["_final_obs"]``; ``infos["reward_components"]``: term -> (E, N). An env
factory that offers ``vector_env(num_envs=E, config=..., backend=..., **overrides)`` builds its own
(``jsbsim_env.FormationEnv``: the task core over arrays); any other PettingZoo parallel env is
stepped E at a time by ``ParallelVecEnv``.
"""

from __future__ import annotations

import numpy as np


def _state(env) -> np.ndarray | None:
    """The env's global state, None for an env without one (PettingZoo's ``state`` raises
    NotImplementedError there): only the centralised critics read it."""
    try:
        return env.state()
    except (AttributeError, NotImplementedError):
        return None


class ParallelVecEnv:
    """E PettingZoo parallel envs behind the vector interface, stepped one after the other."""

    def __init__(self, envs: list):
        self.envs = envs
        self.num_envs = len(envs)
        self.possible_agents = list(envs[0].possible_agents)

    def reset(self, *, seed=None, options=None):
        seeds = (
            seed
            if isinstance(seed, (list, tuple))
            else [None if seed is None else seed + k for k in range(self.num_envs)]
        )
        self._obs = [env.reset(seed=None if s is None else int(s))[0] for env, s in zip(self.envs, seeds, strict=True)]
        return self._stack(self._obs), {}

    def _stack(self, obs: list[dict]) -> np.ndarray:
        return np.stack([np.stack([np.asarray(o[a], np.float32) for a in self.possible_agents]) for o in obs])

    def step(self, actions):
        agents, E, N = self.possible_agents, self.num_envs, len(self.possible_agents)
        rew, term, trunc = np.zeros((E, N)), np.zeros((E, N), bool), np.zeros((E, N), bool)
        parts: dict[str, np.ndarray] = {}
        final, metrics, states = {}, {}, {}
        for e, env in enumerate(self.envs):
            o, r, te, tr, info = env.step({a: actions[e, i] for i, a in enumerate(agents)})
            rew[e] = [float(r.get(a, 0.0)) for a in agents]
            term[e] = [bool(te.get(a, False)) for a in agents]
            trunc[e] = [bool(tr.get(a, False)) for a in agents]
            for i, a in enumerate(agents):
                for k, v in info.get(a, {}).get("reward_components", {}).items():
                    parts.setdefault(k, np.full((E, N), np.nan))[e, i] = v
            ended = term[e] | trunc[e]
            if ended.any():
                if not ended.all():
                    raise RuntimeError(
                        "env contract: an episode must end for all agents at once "
                        f"(ended: {dict(zip(agents, ended.tolist(), strict=True))})"
                    )
                final[e] = o
                metrics[e] = next(
                    (info[a]["episode_metrics"] for a in agents if "episode_metrics" in info.get(a, {})), {}
                )
                if (st := _state(env)) is not None:
                    states[e] = st
                o = env.reset()[0]
            self._obs[e] = o
        infos = {"reward_components": parts}
        if final:
            mask = np.zeros(E, bool)
            mask[list(final)] = True
            obs = self._stack([final.get(e, self._obs[e]) for e in range(E)])
            infos.update(final_obs=obs, _final_obs=mask)
            names = sorted({m for d in metrics.values() for m in d})
            infos["episode_metrics"] = {
                m: np.array([metrics.get(e, {}).get(m, np.nan) for e in range(E)], float) for m in names
            }
            if states:
                infos["final_state"] = np.stack([states.get(e, self.envs[e].state()) for e in range(E)])
        return self._stack(self._obs), rew, term, trunc, infos

    def state(self) -> np.ndarray:
        return np.stack([env.state() for env in self.envs])

    def close(self) -> None:
        for env in self.envs:
            env.close()
