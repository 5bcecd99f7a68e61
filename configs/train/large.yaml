# The mission configuration (configs/train/mission.yaml) scaled to 8 UAVs and 16 obstacles from this
# file alone: each UAV sees its 3 nearest teammates and the 4 obstacles its course comes nearest, and
# the shared networks take no agent id, so the networks' sizes and the update's cost per sample do
# not grow with the team (tools/bench.py --only scale measures it).
algo:
  name: majppo
  xi: 0.9
  joint_mode: mean
  share_params: true
  agent_id: false           # the slot block tells each UAV its place: no input that grows with the team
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
    num_uavs: 8
    num_obstacles: 16
    obstacle_box: {pn: [400, 700], pe: [-300, 300], h: [150, 250]}
    observation__nearest_uavs: 3        # the observation's size does not grow with the team ...
    observation__nearest_obstacles: 4   # ... nor with the field
train:
  iterations: 400
  episodes_per_iteration: 32  # x up to 50 steps = 1,600 env steps per iteration
  checkpoint_every: 25
  seed: 0
  workers: null
  eval_episodes: 10
