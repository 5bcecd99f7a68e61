# The paper's learner as written (configs/train/paper.yaml, L2 0.01 as Adam's weight decay) against
# the paper study's, which has no L2 (configs/study/paper.yaml; its runs are shared), at 632 k env steps:
#   majppo study configs/study/paper_l2.yaml
name: paper_l2
config: configs/train/paper.yaml
runs: paper
seeds: [1, 2, 3]
validation: {seed: 5000, episodes: 50}
test: {seed: 1000, episodes: 100}
baseline: true
rows:
  majppo: [train.iterations=632, ppo.l2=0]
  majppo_l2: [train.iterations=632]
  maippo: [train.iterations=632, ppo.l2=0, algo.name=maippo]
  maippo_l2: [train.iterations=632, algo.name=maippo]
# the paper's Figure 4 is the training return: its height and how far it falls back are columns too
table: [return, E_d, E_h, E_v, collision, success, train_return, train_return_drop]
train_curve: {y: return, x: env_steps, window: 20}  # the training return, as the paper plots it
compare: [[majppo, majppo_l2], [maippo, maippo_l2]]
