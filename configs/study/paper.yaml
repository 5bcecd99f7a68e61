# The algorithms on the paper's own reward, observation and learner (configs/train/paper.yaml), at the
# mission configuration's budget (about 632 k env steps: 632 iterations of 1,000 instead of 10,000),
# with one change: no L2 (ppo.l2=0). With the paper's 0.01 this learner did not learn at this budget
# (seed 1; likely because its advantages and values are normalised, not in the paper, so the decay
# weighs on losses of order one): configs/study/paper_l2.yaml measures it.
#   majppo study configs/study/paper.yaml
name: paper
config: configs/train/paper.yaml
seeds: [1, 2, 3, 4, 5]
validation: {seed: 5000, episodes: 50}
test: {seed: 1000, episodes: 100}
baseline: true
rows:
  majppo: [train.iterations=632, ppo.l2=0]
  maippo: [train.iterations=632, ppo.l2=0, algo.name=maippo]
  mappo: [train.iterations=632, ppo.l2=0, algo.name=mappo]
  majppo_ema: [train.iterations=632, ppo.l2=0, algo.joint_mode=ema]
# the paper's Figure 4 is the training return: its height and how far it falls back are columns too
table: [return, E_d, E_h, E_v, collision, success, train_return, train_return_drop]
train_curve: {y: return, x: env_steps, window: 20}  # the training return, as the paper plots it
compare: [[majppo, maippo], [majppo, mappo], [majppo, majppo_ema]]
