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
from .task.scenario import Scenario, ScenarioError, load_scenario
from .task.single_agent import OneAgentParallelEnv, single_uav
from .task.vector_env import FormationVecEnv

# The composition root: the task names its action prior (action.prior: scripted) and does not import
# the baselines; the scripted baseline is registered as that prior here (jsbsim_env.task.priors).
register_prior("scripted", ScriptedPolicy)

if "jsbsim_env/UAVNavigation-v0" not in gymnasium.registry:
    gymnasium.register(id="jsbsim_env/UAVNavigation-v0", entry_point="jsbsim_env.task.navigation_env:UAVNavigationEnv")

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
    "load_scenario",
    "single_uav",
    "trim",
]
