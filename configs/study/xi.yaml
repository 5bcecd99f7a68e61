# The paper's claim 2 (Figure 6): the choice of xi matters, xi = 0.9 better than 0.8, 0.99 and 0.999,
# xi -> 1 tending to MAIPPO. MAJPPO on the mission configuration at its first default's 400
# iterations (the budget of these runs); the runs of xi = 0.9 (row mission_400) and xi = 1 (row
# maippo, the same learner exactly) are configs/study/mission.yaml's, shared:
#   majppo study configs/study/xi.yaml
name: xi
runs: mission
config: configs/train/mission.yaml
seeds: [1, 2, 3]
validation: {seed: 5000, episodes: 200}
test: {seed: 1000, episodes: 100}
baseline: false
rows:
  xi_0.8: [algo.xi=0.8, train.iterations=400]
  mission_400: [train.iterations=400]                # xi = 0.9
  xi_0.99: [algo.xi=0.99, train.iterations=400]
  xi_0.999: [algo.xi=0.999, train.iterations=400]
  maippo: [algo.name=maippo, train.iterations=400]  # xi = 1
compare: [[mission_400, xi_0.8], [mission_400, xi_0.99], [mission_400, xi_0.999], [mission_400, maippo]]
