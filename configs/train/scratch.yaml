# MAJPPO from scratch on the mission scenario (configs/scenario/mission.yaml): the action is the
# attitude command itself, as in the paper (no scripted prior). It trains on the compiled reference
# model in vector envs (train.num_envs episodes a worker, the policy run once a step for all of
# them) and is judged on JSBSim (majppo eval --set env.backend=jsbsim). One shared feed-forward
# actor and one shared critic with the agent's one-hot id; the joint value stays per agent.
algo:
  name: majppo
  xi: 0.9
  joint_mode: mean
  share_params: true
model:
  arch: mlp
  fc_hidden: 64
  action_var: 0.04          # std 0.2 rad / 0.2 throttle at the start
  learn_std: true
  obs_norm: true
ppo:
  lr: 1.0e-3                # chosen over 3e-4 on the validation episodes (configs/study/scratch_choices.yaml)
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
train:
  iterations: 240               # the 30-minute budget on 2 cores (docs/results.md)
  episodes_per_iteration: 512   # x up to 50 steps = 25,600 env steps an iteration
  num_envs: 256                 # episodes of each worker's vector env
  inference_batch: 256          # rows of every policy call (whole blocks: the same bits on any worker count)
  checkpoint_every: 25
  seed: 0
  workers: null
  eval_episodes: 0
