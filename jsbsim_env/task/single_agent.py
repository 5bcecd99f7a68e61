"""A Gymnasium env as a PettingZoo parallel env of one agent: the multi-agent trainer trains the
paper's single-UAV task (UAVNavigationEnv, section 6.2) as it is, with no copy of itself.

``single_uav(control=..., config=..., backend=..., episode_steps=..., **scenario_overrides)`` is
the factory a training config names (``env.factory: "jsbsim_env:single_uav"``).
"""

from __future__ import annotations

from pettingzoo import ParallelEnv

from .navigation_env import UAVNavigationEnv

AGENT = "uav_0"


class OneAgentParallelEnv(ParallelEnv):
    """Dicts of one agent around a Gymnasium env; the agent leaves when its episode ends."""

    def __init__(self, env, agent: str = AGENT):
        self.env = env
        self.possible_agents = [agent]
        self.agents: list[str] = []
        self.metadata = env.metadata
        self.render_mode = env.render_mode

    @property
    def scenario(self):
        return self.env.scenario

    def observation_space(self, agent):
        return self.env.observation_space

    def action_space(self, agent):
        return self.env.action_space

    def reset(self, seed=None, options=None):
        obs, info = self.env.reset(seed=seed, options=options)
        self.agents = list(self.possible_agents)
        a = self.possible_agents[0]
        return {a: obs}, {a: info}

    def step(self, actions):
        a = self.possible_agents[0]
        if a not in actions:
            raise ValueError(f"actions: no action for {a!r} (got {sorted(actions)})")
        obs, reward, terminated, truncated, info = self.env.step(actions[a])
        if terminated or truncated:
            self.agents = []
        return {a: obs}, {a: reward}, {a: terminated}, {a: truncated}, {a: info}

    def render(self):
        return self.env.render()

    def close(self):
        self.env.close()


def single_uav(control: str = "attitude", config=None, backend: str | None = None, **overrides) -> OneAgentParallelEnv:
    """UAVNavigationEnv (method 1: control="surface", method 2: "attitude") as a one-agent parallel env."""
    return OneAgentParallelEnv(UAVNavigationEnv(control, config=config, backend=backend, **overrides))
