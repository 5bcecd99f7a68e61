# A short MAJPPO run meant to learn visibly in about 20 minutes on a 2-core machine with the JSBSim
# formation env (to be tuned once the env exists): larger learning rate, fewer epochs than the paper.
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
  minibatch_size: 500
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
  iterations: 100
  episodes_per_iteration: 20
  checkpoint_every: 10
  seed: 0
  workers: null
  eval_episodes: 10
