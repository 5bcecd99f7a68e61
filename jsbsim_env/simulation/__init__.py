"""The simulation room: the aircraft's parameters and airframe uncertainty, the attitude autopilot, the
UAV interface and its factory (``UAV``) with the JSBSim and ODE backends, the air (wind), trim.
It imports nothing of the other rooms (task, baselines, recording, validation): tests/test_layering.py."""
