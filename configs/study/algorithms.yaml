# The paper's claim 1 (section 7.2, Table 1, Figure 4): MAJPPO beats MAIPPO, and here MAPPO's
# centralised critic too, with MAJPPO's other joint value (algo.joint_mode=ema) and the scripted
# baseline as rows. On the mission configuration at its first default's 400 iterations (632 k env
# steps, the budget these runs share); the runs are configs/study/mission.yaml's rows of the same
# names (mission_400: MAJPPO, xi = 0.9, the mean joint value), shared:
#   majppo study configs/study/algorithms.yaml
name: algorithms
runs: mission
config: configs/train/mission.yaml
seeds: [1, 2, 3, 4, 5]
validation: {seed: 5000, episodes: 200}
test: {seed: 1000, episodes: 100}
baseline: true
rows:
  mission_400: [train.iterations=400]
  majppo_ema: [algo.joint_mode=ema, train.iterations=400]
  maippo: [algo.name=maippo, train.iterations=400]
  mappo: [algo.name=mappo, train.iterations=400]
compare: [[mission_400, maippo], [mission_400, mappo], [majppo_ema, maippo], [majppo_ema, mappo], [mission_400, majppo_ema]]
