# The paper's claim 2 (Figure 6): the choice of xi matters, xi = 0.9 better than 0.8, 0.99 and 0.999,
# xi -> 1 tending to MAIPPO. MAJPPO on the mission configuration; the runs of xi = 0.9 (row mission)
# and xi = 1 (row maippo, the same learner exactly) are configs/study/mission.yaml's, shared:
#   python tools/study.py configs/study/xi.yaml
name: xi
runs: mission
config: configs/train/mission.yaml
seeds: [1, 2, 3]
validation: {seed: 5000, episodes: 50}
test: {seed: 1000, episodes: 100}
baseline: false
rows:
  xi_0.8: [algo.xi=0.8]
  mission: []                 # xi = 0.9
  xi_0.99: [algo.xi=0.99]
  xi_0.999: [algo.xi=0.999]
  maippo: [algo.name=maippo]  # xi = 1
compare: [[mission, xi_0.8], [mission, xi_0.99], [mission, xi_0.999], [mission, maippo]]
