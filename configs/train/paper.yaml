# Paper section 7.1 exactly (Adam lr 1e-4, clip 0.2, gamma 0.995, lambda 0.95, 20 episodes of 50 steps
# per iteration, 20 epochs in minibatches of 512 samples, L2 0.01, entropy 0.001, 10,000 iterations,
# MAJPPO with xi = 0.9; networks of 7.1.1). Keys marked "not in the paper" are implementation choices.
algo:
  name: majppo
  xi: 0.9
  joint_mode: mean          # V_joint^i = xi V^i + (1 - xi) mean_{j != i} V^j
  share_params: false
model:
  lstm_hidden: 128
  fc_hidden: 128
  action_var: 0.05          # fixed covariance 0.05 I
  learn_std: false
  actor_out_gain: 0.01      # not in the paper (orthogonal init, small last-layer gain)
  obs_norm: true            # not in the paper (running observation normalisation)
  obs_clip: 10.0
ppo:
  lr: 1.0e-4
  clip: 0.2
  gamma: 0.995
  lam: 0.95
  epochs: 20
  minibatch_size: 512
  chunk_len: 10             # not in the paper (recurrent training in chunks of 10 steps)
  entropy_coef: 0.001
  l2: 0.01                  # as Adam weight_decay (coupled L2)
  max_grad_norm: 0.5        # not in the paper
  value_norm: true          # not in the paper
  adv_norm: true            # not in the paper
env:
  factory: "jsbsim_env:FormationEnv"
  scenario: null            # the env's default scenario: the paper's (3 UAVs, 6 obstacles)
  backend: jsbsim
  overrides: {}
train:
  iterations: 10000
  episodes_per_iteration: 20  # x 50 steps = 1000 samples per iteration
  checkpoint_every: 50      # not in the paper (also the evaluation interval: eval_episodes)
  seed: 0
  workers: null             # null = os.cpu_count()
  eval_episodes: 20
