# The first scratch configuration (configs/train/scratch.yaml with Adam at 3e-4, the rate it had until
# configs/study/scratch_choices.yaml chose 1e-3), 5 seeds at growing budgets, judged on JSBSim beside
# the scripted baseline flown there; kept as measured (each row restates the settings of the config
# that have changed since, so that the runs stay the grid's):
#   majppo study configs/study/scratch_lr3e-4.yaml --no-train
name: scratch_lr3e-4
config: configs/train/scratch.yaml
seeds: [1, 2, 3, 4, 5]
validation: {seed: 5000, episodes: 100}
test: {seed: 1000, episodes: 100}
baseline: true
evaluate: {name: jsbsim, set: [env.backend=jsbsim]}
rows:
  steps_1M: [ppo.lr=3.0e-4, train.iterations=42]
  steps_4M: [ppo.lr=3.0e-4, train.iterations=165]
  scratch: [ppo.lr=3.0e-4]
extends: {steps_4M: steps_1M, scratch: steps_4M}
compare: [[scratch, scripted]]
train_curve: {y: collision_rate, x: env_steps, window: 10}
growth: [collision, success, E_d]
