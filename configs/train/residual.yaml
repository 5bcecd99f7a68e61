# The residual learner of configs/train/mission.yaml (MAJPPO correcting the scripted baseline's command
# by at most 0.25 per channel) trained as configs/train/scratch.yaml trains: on the compiled reference
# model in vector envs, 512 episodes an iteration, 240 iterations (about 5.8 M env steps), with the
# scratch configuration's PPO settings for batches of that size. Judged on JSBSim by
# configs/study/residual.yaml, beside the scratch runs' growth.
algo:
  name: majppo
  xi: 0.9
  joint_mode: mean
  share_params: true
model:
  arch: mlp
  fc_hidden: 64
  action_var: 0.01          # std 0.1 rad / 0.1 throttle: explores around the baseline's flight
  learn_std: true
  actor_out_gain: 0.01      # starts as the baseline itself
  obs_norm: true
ppo:
  lr: 3.0e-4
  clip: 0.2
  gamma: 0.99
  lam: 0.95
  epochs: 5
  minibatch_size: 4096
  chunk_len: 10
  entropy_coef: 0.0
  l2: 0.0
  max_grad_norm: 0.5
  target_kl: 0.02
env:
  factory: "jsbsim_env:FormationEnv"
  scenario: configs/scenario/mission.yaml
  backend: ode_numba
  overrides:
    action__prior: scripted
    action__residual: 0.25
train:
  iterations: 240
  episodes_per_iteration: 512
  num_envs: 256
  inference_batch: 256
  checkpoint_every: 25
  seed: 0
  workers: null
  eval_episodes: 0
