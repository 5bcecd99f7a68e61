# The paper's claim 1 where learning happens: MAJPPO (xi = 0.9, row scratch: configs/train/scratch.yaml,
# whose runs configs/study/scratch.yaml shares) against MAIPPO and MAPPO's centralised critic, from
# scratch on the mission reward, at the scratch configuration's budget, judged on JSBSim:
#   majppo study configs/study/scratch_algorithms.yaml
name: scratch_algorithms
runs: scratch
config: configs/train/scratch.yaml
seeds: [1, 2, 3, 4, 5]
validation: {seed: 5000, episodes: 100}
test: {seed: 1000, episodes: 100}
baseline: true
evaluate: {name: jsbsim, set: [env.backend=jsbsim]}
rows:
  scratch: []
  maippo: [algo.name=maippo]
  mappo: [algo.name=mappo]
compare: [[scratch, maippo], [scratch, mappo]]
