# A short MAJPPO run meant to learn visibly in about 20 minutes on a 2-core machine with the JSBSim
# formation env. Sizing (to be re-tuned once the env exists): the JSBSim backend steps 3 UAVs through
# one 0.5 s agent step in ~1.1 ms, so 2 workers collect 2000 steps in ~1.5-2 s and the update below
# (5 epochs, minibatches of 1000 steps) takes ~0.7 s: ~2.5 s per iteration, 250 iterations = 500k
# env steps in ~10-15 min. Larger learning rate and fewer epochs than the paper; weaker L2.
algo:
  name: majppo
  xi: 0.9
  joint_mode: mean
model:
  action_var: 0.05
  obs_norm: true
ppo:
  lr: 3.0e-4
  clip: 0.2
  gamma: 0.995
  lam: 0.95
  epochs: 5
  minibatch_size: 1000
  chunk_len: 10
  entropy_coef: 0.001
  l2: 0.0001
  max_grad_norm: 0.5
env:
  factory: "jsbsim_env:FormationEnv"
  scenario: null
  backend: jsbsim
  overrides: {}
train:
  iterations: 250
  episodes_per_iteration: 40
  checkpoint_every: 25
  seed: 0
  workers: null
  eval_episodes: 10
