# The mission configuration trained in other conditions than calm air on JSBSim, each row evaluated
# here in the env it was trained in. Against the calm-trained policy in the same conditions:
# tools/conditions.py (docs/wind.md, "Policies in conditions they were not trained in"). The runs are kept
# with the mission study's:
#   majppo study configs/study/trained_in.yaml --rows gusts_trained
name: trained_in
runs: mission
config: configs/train/mission.yaml
seeds: [1, 2, 3]
validation: {seed: 5000, episodes: 200}
test: {seed: 1000, episodes: 100}
baseline: false               # the baseline's row would be calm air
rows:
  gusts_trained: [env.overrides.wind__gusts=moderate, train.iterations=400]  # at the first default's budget
  airframe_trained: [env.overrides.randomize__mass=0.1, env.overrides.randomize__inertia=0.2,  # the airframe
                     env.overrides.randomize__C_L_alpha=0.1, env.overrides.randomize__C_D_p=0.2,  # condition of
                     env.overrides.randomize__C_m_alpha=0.2, env.overrides.randomize__C_m_q=0.2,  # conditions/air.yaml
                     env.overrides.randomize__k_motor=0.05]
  ode_trained: [env.backend=ode_numba, train.iterations=400]  # on the compiled reference model, at the calm
                                                            # runs' budget; both backends: configs/conditions/backends.yaml
