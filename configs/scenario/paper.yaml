# The paper's formation scenario (sections 6.3, 7.1.2, 7.2): 3 UAVs, 6 obstacles, 50 steps of 0.5 s.
num_uavs: 3
num_obstacles: 6
uav_boxes:            # initial pn, pe per UAV (m), uniform
  - {pn: [0, 100], pe: [0, 100]}
  - {pn: [0, 100], pe: [-100, 0]}
  - {pn: [-100, 0], pe: [-50, 50]}
common_box:           # initial ranges shared by all UAVs (m, m/s, rad, rad/s), uniform
  h: [160, 240]
  u: [10, 40]
  v: [1, 5]
  w: [1, 5]
  phi: [-0.5, 0.5]
  theta: [-0.5, 0.5]
  psi: [-0.5, 0.5]
  p: [-0.5, 0.5]
  q: [-0.5, 0.5]
  r: [-0.5, 0.5]
uav_spacing: 100.0    # UAV i beyond the listed boxes: box i mod 3, moved 100 m back per wrap
obstacle_radius: 20.0
obstacle_box: {pn: [400, 700], pe: [-200, 200], h: [150, 250]}   # obstacle centres, uniform
target: {pn: 1000.0, pe: 0.0, h: 200.0}
V_target: 40.0
d_form: 50.0
d_detection: 200.0
min_separation: 5.0   # not in the paper: UAVs closer than this have collided
success_distance: 100.0
agent_step: 0.5
episode_steps: 50
sim_hz: 120.0
backend: jsbsim
aircraft: aerosonde
autopilot: {}         # AutopilotGains overrides; the paper's Tables A1-A3 by default
reward:
  variant: paper      # paper | tracking (see jsbsim_env/task/scenario.py RewardConfig)
  K: 100.0
  alpha_s: 0.5
  alpha_f: 0.4
  alpha_o: 0.1
  eta_h: 5.0
  eta_v: 2.0
  # contact_penalty and navigation default from the variant (paper: -1000.0 and target;
  # tracking: -100000.0 and schedule); set them here to override either.
  crash_penalty_steps: true
observation:
  attitude: false
  heading: false
  time: false
