# The learning study of the mission configuration (README, "Learning the mission"):
#   python tools/study.py configs/study/mission.yaml [--rows mission lstm ...]
# Each row is the mission config with the listed overrides; rows other than `mission` change one
# thing each, so that the table shows what each choice is worth.
name: mission
config: configs/train/mission.yaml
seeds: [1, 2, 3, 4, 5]
validation: {seed: 5000, episodes: 50}
test: {seed: 1000, episodes: 100}
baseline: true
rows:
  mission: []
  no_prior: [env.overrides.action__prior=none, model.action_var=0.0625]  # learned from scratch, std 0.25
  lstm: [model.arch=lstm, model.lstm_hidden=64]
  separate_params: [algo.share_params=false]
  fixed_std: [model.learn_std=false]
  range_sensor: [env.overrides.observation__obstacle_sensor=range]
  bearing_range: [env.overrides.observation__obstacle_sensor=bearing_range, env.overrides.observation__obstacle_order=range]
  nearest_first: [env.overrides.observation__obstacle_order=range]
  team_termination: [env.overrides.termination=team]
  no_shaping: [env.overrides.reward__mission__w_shaping=0.0]
  no_relative: [env.overrides.observation__relative=false, env.overrides.observation__slot=false]
  maippo: [algo.name=maippo]               # = MAJPPO with xi = 1 (tests/test_majppo_train.py)
  mappo: [algo.name=mappo]
  majppo_ema: [algo.joint_mode=ema]        # MAJPPO's other joint value (majppo.algos.joint_values)
  gamma_995: [ppo.gamma=0.995]
  lr_1e-3: [ppo.lr=1.0e-3]
  epochs_5: [ppo.epochs=5]
  episodes_64: [train.episodes_per_iteration=64, train.iterations=200]  # twice the batch, the same env steps
  no_target_kl: [ppo.target_kl=null]
  unit_weights: [env.overrides.reward__mission__w_speed=1.0, env.overrides.reward__mission__w_altitude=1.0]
  wide_residual: [env.overrides.action__residual=0.5]
  speed_weight_5: [env.overrides.reward__mission__w_speed=5.0]
  course_target: [env.overrides.reward__mission__course_speed=target]  # slowing near obstacles does not pay
  course_depart: [env.overrides.reward__mission__course_speed=target, env.overrides.reward__mission__slot_schedule=depart]  # ... nor falling back into the slots
  throttle_residual_0.05: [env.overrides.action__residual_throttle=0.05]  # the speed hold left to the baseline
  iterations_500: [train.iterations=500]  # 25 % longer: 26 min with 2 workers on 2 cores, under 0.8 M env steps
  throttle_500: [env.overrides.action__residual_throttle=0.05, train.iterations=500]
  decay_500: [train.iterations=500, ppo.lr_decay=0.2]  # iterations_500 with the rates falling to 0 over its last 100
  depart_500: [env.overrides.reward__mission__slot_schedule=depart, train.iterations=500]  # slots level with the team
# Rows that only train longer continue the finished runs of their base (tools/study.py: the same runs).
extends: {iterations_500: mission, throttle_500: throttle_residual_0.05, decay_500: mission}
# The paper's claim 1 (MAJPPO beats MAIPPO), and MAJPPO against MAPPO's centralised critic:
compare: [[mission, maippo], [mission, mappo], [mission, majppo_ema]]
