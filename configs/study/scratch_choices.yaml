# The learning setup of configs/train/scratch.yaml, one choice at a time, decided on the validation
# episodes (5000-5099, on JSBSim) by the rule docs/results.md writes down before the runs: a change
# replaces the setting before it if over seeds 1-3 its mean collision rate is lower by at least 1
# point and its mean success is not lower, or both are within 1 point and its mean E_d is lower by
# at least 10 %. Row scratch is the configuration as it stands (its runs: configs/study/scratch.yaml's);
# each other row the setting a choice replaced, or a candidate.
#   majppo study configs/study/scratch_choices.yaml --seeds 1 2 3 --jobs 3 --workers 1
name: scratch_choices
runs: scratch
config: configs/train/scratch.yaml
seeds: [1, 2, 3]
validation: {seed: 5000, episodes: 100}
test: {seed: 1000, episodes: 100}
baseline: true
evaluate: {name: jsbsim, set: [env.backend=jsbsim]}
part: validation
rows:
  scratch: []
  # chosen 2026-12-25: Adam at 1e-3 over 3e-4, whose updates moved the policy little (approx-KL
  # 0.003-0.007 and clip fraction 0.02-0.09, against a target_kl of 0.02)
  lr_3e-4: [ppo.lr=3.0e-4]
compare: [[scratch, lr_3e-4]]
