# MAJPPO from scratch (configs/train/scratch.yaml): trained on the compiled reference model, judged
# on JSBSim, beside the scripted baseline flown on JSBSim on the same episodes:
#   majppo study configs/study/scratch.yaml [--rows scratch] [--seeds 1 2 3]
# The rows are one run each seed at growing budgets: each continues the one before it (extends;
# resume is exact, so it is the run trained from the start), and the table shows how learning grows
# with experience. Their env steps are in the JSON (an iteration is 512 episodes of up to 50 steps).
name: scratch
config: configs/train/scratch.yaml
seeds: [1, 2, 3, 4, 5]
validation: {seed: 5000, episodes: 100}
test: {seed: 1000, episodes: 100}
baseline: true
evaluate: {name: jsbsim, set: [env.backend=jsbsim]}
rows:
  steps_1M: [train.iterations=42]    # about 1 M env steps
  steps_4M: [train.iterations=165]   # about 4 M
  scratch: []                        # the config's 240 iterations
  steps_16M: [train.iterations=640]  # about 16 M
extends: {steps_4M: steps_1M, scratch: steps_4M, steps_16M: scratch}
compare: [[scratch, scripted]]
train_curve: {y: collision_rate, x: env_steps, window: 10}
growth: [collision, success, E_d]  # scratch_growth.png: the held-out figures against env steps
