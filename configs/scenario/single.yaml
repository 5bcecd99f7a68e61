# The paper's single-UAV task (section 6.2) for jsbsim_env:single_uav: UAV 1's start box of the
# paper's scenario, no obstacles, and a target 200-300 m ahead: reachable within the 10 s episode of
# method 1 (100 steps of 0.1 s), which method 2 flies as 20 steps of 0.5 s (configs/train/single.yaml).
num_uavs: 1
num_obstacles: 0
target: {pn: 300.0, pe: 0.0, h: 200.0}
success_distance: 25.0   # m: the closest approach that counts as reaching the target
