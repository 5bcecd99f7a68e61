# How the residual learner (configs/train/residual.yaml) grows with experience at the scratch runs'
# budgets, judged on JSBSim beside the scripted baseline (the figure: residual_growth.png; the
# scratch runs': scratch_growth.png):
#   majppo study configs/study/residual.yaml
name: residual
config: configs/train/residual.yaml
seeds: [1, 2, 3]
validation: {seed: 5000, episodes: 100}
test: {seed: 1000, episodes: 100}
baseline: true
evaluate: {name: jsbsim, set: [env.backend=jsbsim]}
rows:
  residual_1M: [train.iterations=42]
  residual_4M: [train.iterations=165]
  residual: []
extends: {residual_4M: residual_1M, residual: residual_4M}
compare: [[residual, scripted]]
growth: [collision, success, E_d]
