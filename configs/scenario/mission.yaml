# The paper's scenario (UAVs, obstacles, target, timing) flown as a mission: the reward that cannot
# be gamed (reward.variant: mission, jsbsim_env/task/rewards.py) and an observation Markov enough for a
# feed-forward policy (jsbsim_env/task/observation.py). Metrics are the paper's and do not depend on it.
obstacle_contact_ends: true   # a UAV that hits an obstacle is lost, as in a crash
termination: own              # only the lost UAV terminates and pays; the others' episodes are cut
reward:
  variant: mission
  mission:
    w_slot: 2.0               # the formation's track outweighs a detour around the obstacle field
    w_speed: 3.0              # a learner that trades airspeed for its slot pays what E_v measures
    w_altitude: 2.0           # ... and the same for altitude and E_h
    slot_cap: 10.0            # ... at any distance the team can reach (a cap of 2 made detours cheap)
    altitude_cap: 10.0        # 200 m: down to the ground (a cap of 2 made flying under the obstacles cheap)
    w_shaping: 10.0           # credits the turn that opened the miss distance to the step that made it
    loss: 50.0                # a lost UAV costs this more, however late (a last-step crash cost little)
observation:
  attitude: true
  heading: true
  time: true
  relative: true
  slot: true
  obstacle_sensor: approach   # per obstacle: time and offset of the closest point of the present course
  obstacle_order: approach    # the obstacle the course comes nearest first
