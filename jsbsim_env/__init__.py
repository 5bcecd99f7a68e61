"""JSBSim environments for the MAJPPO paper's fixed-wing UAVs: backends, trim, environments."""

import gymnasium

from .baselines.policies import ScriptedPolicy
from .simulation.autopilot import AutopilotGains
from .simulation.params import AEROSONDE, AircraftParams
from .simulation.trim import trim
from .simulation.uav import COMMAND_NAMES, STATE_NAMES, SURFACE_NAMES, UAV, SimulationDiverged, UAVBackend
from .task.formation_env import FormationEnv
from .task.navigation_env import UAVNavigationEnv
from .task.priors import register_prior
from .task.scenario import Scenario, ScenarioError, UnknownArgument, load_scenario
from .task.single_agent import OneAgentParallelEnv, single_uav
from .task.vector_env import FormationVecEnv

# The composition root: the task names its action prior (action.prior: scripted) and does not import
# the baselines; the scripted baseline is registered as that prior here (jsbsim_env.task.priors).
register_prior("scripted", ScriptedPolicy)

# The paper's env as it is (control="attitude" by default), and one id per control mode with the
# stock clients' defaults (actions in [-1, 1], observations and step rewards of the order of 1, the
# episode's length as max_episode_steps); Formation-v0: the vector env of E formation episodes
# (gymnasium.make_vec).
_NAVIGATION = "jsbsim_env.task.navigation_env:UAVNavigationEnv"
_CLIENTS = {"unit_actions": True, "unit_observations": True, "reward_scale": 1e-3}
_IDS = {
    "jsbsim_env/UAVNavigation-v0": dict(entry_point=_NAVIGATION),
    "jsbsim_env/UAVNavigationAttitude-v0": dict(
        entry_point=_NAVIGATION, max_episode_steps=50, kwargs={"control": "attitude", **_CLIENTS}
    ),
    "jsbsim_env/UAVNavigationSurface-v0": dict(
        entry_point=_NAVIGATION, max_episode_steps=100, kwargs={"control": "surface", **_CLIENTS}
    ),
    "jsbsim_env/Formation-v0": dict(entry_point=None, vector_entry_point="jsbsim_env.task.vector_env:FormationVecEnv"),
}
for _id, _spec in _IDS.items():
    if _id not in gymnasium.registry:
        gymnasium.register(id=_id, **_spec)

__all__ = [
    "AEROSONDE",
    "AircraftParams",
    "AutopilotGains",
    "COMMAND_NAMES",
    "FormationEnv",
    "FormationVecEnv",
    "OneAgentParallelEnv",
    "STATE_NAMES",
    "SURFACE_NAMES",
    "Scenario",
    "ScenarioError",
    "SimulationDiverged",
    "UAV",
    "UAVBackend",
    "UAVNavigationEnv",
    "UnknownArgument",
    "load_scenario",
    "single_uav",
    "trim",
]
