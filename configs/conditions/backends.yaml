# Sim-to-sim transfer: a run flown on both backends (tools/conditions.py --conditions
# configs/conditions/backends.yaml); the run's own backend is one of the rows.
jsbsim: [env.backend=jsbsim]
ode: [env.backend=ode_numba]
