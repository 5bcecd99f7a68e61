# The trainer's own pure-numpy toy formation task (majppo.toy): learns in a minute on 2 cores.
algo:
  name: majppo
  xi: 0.9
ppo:
  lr: 1.0e-3
  epochs: 5
  minibatch_size: 160
  chunk_len: 10
  l2: 0.0
env:
  factory: "majppo.toy:ToyFormationEnv"
  backend: numpy
train:
  iterations: 30
  episodes_per_iteration: 16
  checkpoint_every: 10
  eval_episodes: 8
