# The scratch runs (configs/study/scratch.yaml, whose runs this grid shares) judged on the compiled
# reference model they trained on, beside the same runs judged on JSBSim; gap: the sim-to-sim gap
# per metric (the compiled model less JSBSim), with its CI over the seeds both grids hold.
#   majppo study configs/study/scratch_ode.yaml --no-train
name: scratch_ode
runs: scratch
config: configs/train/scratch.yaml
seeds: [1, 2, 3, 4, 5]
validation: {seed: 5000, episodes: 100}
test: {seed: 1000, episodes: 100}
baseline: true
gap: true
evaluate: {name: ode, set: [env.backend=ode_numba]}
rows:
  scratch: []
