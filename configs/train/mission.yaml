# MAJPPO on the mission scenario (configs/scenario/mission.yaml): the default of tools/run-main.sh.
# The action corrects the scripted baseline's command by at most 0.25 per channel (residual policy
# learning); one shared feed-forward actor and one shared critic with the agent's one-hot id (the
# joint value stays per agent), a learned state-independent std, PPO settings of common practice;
# 500 iterations (about 790 k env steps: episodes that end at a contact are shorter). docs/results.md,
# "Learning the mission": its results; configs/study/mission.yaml: the rows that vary one choice each.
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
  actor_out_gain: 0.01
  obs_norm: true
ppo:
  lr: 3.0e-4
  clip: 0.2
  gamma: 0.99
  lam: 0.95
  epochs: 10
  minibatch_size: 800
  chunk_len: 10
  entropy_coef: 0.0
  l2: 0.0
  max_grad_norm: 0.5
  target_kl: 0.02
env:
  factory: "jsbsim_env:FormationEnv"
  scenario: configs/scenario/mission.yaml
  backend: jsbsim
  overrides:
    action__prior: scripted   # the env adds the action to the scripted baseline's command
    action__residual: 0.25
train:
  iterations: 500
  episodes_per_iteration: 32  # x up to 50 steps = 1,600 env steps per iteration
  checkpoint_every: 25
  seed: 0
  workers: null
  eval_episodes: 10
