# The conditions of tools/conditions.py: the mission flies north, so a headwind blows from the north
# (north -V), a crosswind from the west (east +V), a tailwind from the south; gusts are Dryden's at
# low altitude (jsbsim_env.simulation.wind); the airframe's parameters are scaled per episode and UAV within the
# given fractions (jsbsim_env.simulation.airframe). Each is an override of the run's config in the --set grammar.
calm: []
head_5: ["env.overrides.wind__steady=[-5, 0, 0]"]
head_10: ["env.overrides.wind__steady=[-10, 0, 0]"]
cross_5: ["env.overrides.wind__steady=[0, 5, 0]"]
cross_10: ["env.overrides.wind__steady=[0, 10, 0]"]
tail_5: ["env.overrides.wind__steady=[5, 0, 0]"]
tail_10: ["env.overrides.wind__steady=[10, 0, 0]"]
gusts_light: [env.overrides.wind__gusts=light]
gusts_moderate: [env.overrides.wind__gusts=moderate]
gusts_severe: [env.overrides.wind__gusts=severe]
airframe: [env.overrides.randomize__mass=0.1, env.overrides.randomize__inertia=0.2,
           env.overrides.randomize__C_L_alpha=0.1, env.overrides.randomize__C_D_p=0.2,
           env.overrides.randomize__C_m_alpha=0.2, env.overrides.randomize__C_m_q=0.2,
           env.overrides.randomize__k_motor=0.05]
ode: [env.backend=ode_numba]   # the other backend: the reference model, compiled
