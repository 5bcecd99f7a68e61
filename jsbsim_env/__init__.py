"""JSBSim environments for the MAJPPO paper's fixed-wing UAVs: backends, trim, environments."""
from .autopilot import AutopilotGains
from .params import AEROSONDE, AircraftParams
from .trim import trim
from .uav import COMMAND_NAMES, STATE_NAMES, SURFACE_NAMES, UAV, SimulationDiverged, UAVBackend

__all__ = ["AEROSONDE", "AircraftParams", "AutopilotGains", "COMMAND_NAMES", "STATE_NAMES", "SURFACE_NAMES",
           "SimulationDiverged", "UAV", "UAVBackend", "trim"]
