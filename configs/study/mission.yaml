# The learning study of the mission configuration (docs/results.md, "Learning the mission"):
#   majppo study configs/study/mission.yaml [--rows mission lstm ...]
# Each row is the mission config with the listed overrides; rows other than `mission` change one
# thing each, so that the table shows what each choice is worth. The rows trained before the default
# moved from 400 iterations to 500 (`mission_400`, the first default, and the rows around it) keep
# their runs by naming the first default's train.iterations=400.
name: mission
config: configs/train/mission.yaml
seeds: [1, 2, 3, 4, 5]
validation: {seed: 5000, episodes: 200}
test: {seed: 1000, episodes: 100}
baseline: true
rows:
  mission: []
  depart_500: [env.overrides.reward__mission__slot_schedule=depart]  # slots level with the team
  throttle_500: [env.overrides.action__residual_throttle=0.05]      # the speed hold left to the baseline
  decay_500: [ppo.lr_decay=0.2]                                     # the rates falling to 0 over the last 100
  # the first default (400 iterations), and what was varied around it
  mission_400: [train.iterations=400]
  maippo: [algo.name=maippo, train.iterations=400]         # = MAJPPO with xi = 1 (tests/test_majppo_train.py)
  mappo: [algo.name=mappo, train.iterations=400]
  majppo_ema: [algo.joint_mode=ema, train.iterations=400]  # MAJPPO's other joint value (majppo.algos.joint_values)
  no_prior: [env.overrides.action__prior=none, model.action_var=0.0625, train.iterations=400]  # from scratch, std 0.25
  episodes_64: [train.episodes_per_iteration=64, train.iterations=250]  # twice the batch, the same env steps
  speed_weight_5: [env.overrides.reward__mission__w_speed=5.0, train.iterations=400]
  course_target: [env.overrides.reward__mission__course_speed=target, train.iterations=400]  # slowing does not pay
  course_depart: [env.overrides.reward__mission__course_speed=target,  # ... nor falling back into the slots
                  env.overrides.reward__mission__slot_schedule=depart, train.iterations=400]
  throttle_residual_0.05: [env.overrides.action__residual_throttle=0.05, train.iterations=400]
  # one choice changed from the default, not run yet
  lstm: [model.arch=lstm, model.lstm_hidden=64]
  separate_params: [algo.share_params=false]
  fixed_std: [model.learn_std=false]
  range_sensor: [env.overrides.observation__obstacle_sensor=range, env.overrides.observation__obstacle_order=range]
  bearing_range: [env.overrides.observation__obstacle_sensor=bearing_range, env.overrides.observation__obstacle_order=range]
  nearest_first: [env.overrides.observation__obstacle_order=range]
  team_termination: [env.overrides.termination=team]
  no_shaping: [env.overrides.reward__mission__w_shaping=0.0]
  no_relative: [env.overrides.observation__relative=false, env.overrides.observation__slot=false]
  no_attitude_heading_time: [env.overrides.observation__attitude=false, env.overrides.observation__heading=false,
                             env.overrides.observation__time=false]  # the own-state extras off
  gamma_995: [ppo.gamma=0.995]
  lr_1e-3: [ppo.lr=1.0e-3]
  epochs_5: [ppo.epochs=5]
  no_target_kl: [ppo.target_kl=null]
  adv_clip_10: [ppo.adv_clip=10.0]  # the losses' advantages bounded at 10 x the bulk's scale (majppo/README.md)
  terminal_head: ["ppo.value_streams=[terminal]"]  # the terminal cost learned by a value head of its own
  prior_command: [env.overrides.observation__prior_command=true]  # the baseline's coming command observed
  altitude_clearance: [env.overrides.reward__mission__altitude_clearance=60.0]  # a dodge not charged as altitude error
  residual_clearance: [env.overrides.action__residual_clearance=150.0]  # ... or flown as the baseline commands it
  prior_margin_20: [env.overrides.action__prior_margin=20.0]  # the baseline's dodge aiming 20 m clear, not 14
  unit_weights: [env.overrides.reward__mission__w_speed=1.0, env.overrides.reward__mission__w_altitude=1.0]
  wide_residual: [env.overrides.action__residual=0.5]
  safe_distance_50: [env.overrides.reward__mission__safe_distance=50.0]  # the proximity cost from 50 m, not 30
  proximity_8: [env.overrides.reward__mission__w_proximity=8.0]          # ... or weighted twice
  depart_loss_100: [env.overrides.reward__mission__slot_schedule=depart,  # the departing slots, and a
                    env.overrides.reward__mission__loss=100.0]            # lost UAV costing twice as much
  speed_5_proximity_8: [env.overrides.reward__mission__w_speed=5.0,      # speed_weight_5's lower E_v, with the
                        env.overrides.reward__mission__w_proximity=8.0]  # obstacle term grown to keep its weight
# Rows that only train longer continue the finished runs of their base (majppo study: the same runs).
extends: {mission: mission_400, throttle_500: throttle_residual_0.05, decay_500: mission_400}
# The default against its first version and the departing slots (the algorithms against each other:
# configs/study/algorithms.yaml, the paper's claim 1):
compare: [[mission, mission_400], [mission, depart_500]]
