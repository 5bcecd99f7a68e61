# The paper's single-UAV claim (section 6.2): through the attitude loop (method 2) a UAV learns to
# fly to a target more easily than on the surfaces (method 1). Same task, same 10 s episodes, same
# number of episodes (so the same budget in simulated seconds); docs/paper.md, "Reproducing the paper":
#   majppo study configs/study/single.yaml
name: single
config: configs/train/single.yaml
seeds: [1, 2, 3]
validation: {seed: 5000, episodes: 50}
test: {seed: 1000, episodes: 100}
baseline: false
rows:
  attitude: []                                                          # method 2, eq. 13
  surface: [env.overrides.control=surface, env.overrides.episode_steps=100]  # method 1, eq. 11
table: [success, final_distance, min_distance, crash, episodes_to_success]
compare: [[attitude, surface]]
curve: {y: success, x: episodes}
