"""JSBSim aircraft data, installed as ``jsbsim_env.aircraft``: ``<name>/<name>.xml`` plus ``Systems/``."""
