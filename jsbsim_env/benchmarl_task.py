"""The formation task as a BenchMARL task: ``Experiment(task=formation_task(num_uavs=3), ...)``.
BenchMARL takes a new environment as a ``TaskClass`` (its extension point); this one builds TorchRL's
``PettingZooWrapper`` over ``jsbsim_env.formation_v0.parallel_env`` (the client defaults: numeric
infos, actions in [-1, 1]) with the global state for centralised critics. Needs the ``clients`` extra."""

from __future__ import annotations

import copy

from benchmarl.environments.pettingzoo.common import PettingZooClass
from torchrl.envs.libs.pettingzoo import PettingZooWrapper

from . import formation_v0
from .task.scenario import load_scenario


class FormationTaskClass(PettingZooClass):
    """PettingZoo's task class with the formation's env; config: ``formation_v0.parallel_env``'s."""

    def get_env_fun(self, num_envs, continuous_actions, seed, device):
        config = copy.deepcopy(self.config)
        return lambda: PettingZooWrapper(
            formation_v0.parallel_env(**config), use_mask=False, return_state=True, seed=seed, device=device
        )

    def supports_continuous_actions(self) -> bool:
        return True

    def supports_discrete_actions(self) -> bool:
        return False

    def has_state(self) -> bool:
        return True

    def has_render(self, env) -> bool:
        return False

    def max_steps(self, env) -> int:
        c = self.config
        return c.get("max_cycles") or load_scenario(c.get("config"), **_scenario_keys(c)).episode_steps


def _scenario_keys(config: dict) -> dict:
    skip = {"config", "max_cycles", *formation_v0.CLIENT_DEFAULTS, "render_mode", "recording"}
    return {k: v for k, v in config.items() if k not in skip}


def formation_task(**config) -> FormationTaskClass:
    """The BenchMARL task of ``formation_v0.parallel_env(**config)``."""
    return FormationTaskClass("formation", config)
