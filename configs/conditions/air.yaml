# The conditions of tools/conditions.py: the mission flies north, so a headwind blows from the north
# (north -V), a crosswind from the west (east +V), a tailwind from the south; gusts are Dryden's at
# low altitude (jsbsim_env.wind). Each is an override of the run's config in the --set grammar.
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
ode: [env.backend=ode_numba]   # the other backend: the reference model, compiled
