# The paper's single-UAV task (section 6.2): one UAV flies to a target (configs/scenario/single.yaml),
# trained as a one-agent task by the same trainer (PPO: MAIPPO of one agent). Method 2, the attitude
# loop ([theta, phi, delta_t] every 0.5 s, reward eq. 13), by default; method 1, the surfaces
# ([delta_a, delta_e, delta_r, delta_t] every 0.1 s, reward eq. 11), with
#   --set env.overrides.control=surface --set env.overrides.episode_steps=100
# Both fly 10 s episodes, so equal iterations and episodes are equal budgets in simulated seconds
# (configs/study/single.yaml). Learner settings as the mission's (configs/train/mission.yaml).
algo:
  name: maippo
  share_params: true
model:
  arch: mlp
  fc_hidden: 64
  action_var: 0.0625        # initial std 0.25 (rad, surface deflection, throttle)
  learn_std: true
  actor_out_gain: 0.01
  obs_norm: true
ppo:
  lr: 3.0e-4
  clip: 0.2
  gamma: 0.99
  lam: 0.95
  epochs: 10
  minibatch_size: 320
  chunk_len: 10
  entropy_coef: 0.0
  l2: 0.0
  max_grad_norm: 0.5
  target_kl: 0.02
env:
  factory: "jsbsim_env:single_uav"
  scenario: configs/scenario/single.yaml
  backend: jsbsim
  overrides:
    control: attitude
    episode_steps: 20         # 10 s of 0.5 s steps
train:
  iterations: 300
  episodes_per_iteration: 32  # x 10 s = 320 simulated seconds per iteration
  checkpoint_every: 25
  seed: 0
  workers: null
  eval_episodes: 10
