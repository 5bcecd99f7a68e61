# The algorithms on the paper's own reward, observation and learner (configs/train/paper.yaml), at the
# mission configuration's budget (about 632 k env steps: 632 iterations of 1,000 instead of 10,000):
#   python tools/study.py configs/study/paper.yaml
name: paper
config: configs/train/paper.yaml
seeds: [1, 2, 3, 4, 5]
validation: {seed: 5000, episodes: 50}
test: {seed: 1000, episodes: 100}
baseline: true
rows:
  majppo: [train.iterations=632]
  maippo: [train.iterations=632, algo.name=maippo]
  mappo: [train.iterations=632, algo.name=mappo]
  majppo_ema: [train.iterations=632, algo.joint_mode=ema]
compare: [[majppo, maippo], [majppo, mappo], [majppo, majppo_ema]]
