# The controller's configuration (foresight run). Paths are relative to this file; units are in
# the key names. B is the arm's base frame, W the planner's world frame (the published workspace
# is x 0.276..0.724 m, y -0.224..0.224 m in W).
devices: drives.yaml          # the CANopen devices: bus, six CiA 402 axes, the gripper
push_params: push_params.yaml # the planner's push model
can:
  interface: can0             # SocketCAN, on the robot
cycle:                        # the real-time cycle thread (the period is drives.yaml's cycle rate)
  fifo_priority: 80           # SCHED_FIFO; 0 keeps the normal scheduler
  cpu: 1                      # pinned away from CPU 0; -1: any
  lock_memory: true           # mlockall + mallopt
mission:
  safe_height_m: 0.10         # tool point above the table for moves over the scene
  grasp_height_m: 0.005       # pad bottoms above the table while closing on the target
  push_speed_m_s: 0.05        # quasi-static
  grasp_force_n: 40
  home_B_m: [0.45, 0.0, 0.30] # between actions, out of the camera's way
  home_yaw_rad: 0.0
  max_actions: 15
  step_timeout_s: 60
  world_in_base: {x_m: 0.0, y_m: 0.0, yaw_rad: 0.0}  # W's origin in B (published: the same)
tool_box:                     # no set point takes the tool point out of this box (B)
  min_m: [0.15, -0.45, 0.0]
  max_m: [0.85, 0.45, 0.60]
planner:
  kind: mcts                  # mcts, greedy, grasp-only, vft150
  budget_ms: 200              # per decision, from the request
  threads: 2
  grasp_threshold: 0.8        # grasp when the best grasp scores at least this
camera:
  source: replay
  directory: frames
  watchdog_ms: 500
  held_min_top_m: 0.1
