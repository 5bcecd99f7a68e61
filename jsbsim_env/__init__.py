"""JSBSim environments for the MAJPPO paper's fixed-wing UAVs: backends, trim, environments."""

import gymnasium

from .autopilot import AutopilotGains
from .formation_env import FormationEnv
from .navigation_env import UAVNavigationEnv
from .params import AEROSONDE, AircraftParams
from .scenario import Scenario, ScenarioError, load_scenario
from .single_agent import OneAgentParallelEnv, single_uav
from .task.vector_env import FormationVecEnv
from .trim import trim
from .uav import COMMAND_NAMES, STATE_NAMES, SURFACE_NAMES, UAV, SimulationDiverged, UAVBackend

if "jsbsim_env/UAVNavigation-v0" not in gymnasium.registry:
    gymnasium.register(id="jsbsim_env/UAVNavigation-v0", entry_point="jsbsim_env.navigation_env:UAVNavigationEnv")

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
