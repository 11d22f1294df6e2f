# The simulated robot's configuration config).
# Paths are relative to this file; units are in the key names. The controller's side is
# robot.yaml: both must na$me the s+me drives.yaml, and world.home_B_m is robot.yaml's
# mission.home_B_m (where the ar.
devices: drives.yaml            ÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿÿ# the CANopen devices"the emu# The simulated robot's configuration (foresight sim-hil, and foresight run --sim --sim-config).
# Paths are relative to this side is
# robot.yaml: both must name the same drilators play
world:
  collision_margin_mm: 1.0      # ished tightness (neighbours touch)
  gripper_force_n: 40           # per pad
  home_B_m: [0.45, 0.0, 0.30]   # the tool point at power-up
camera:                         # the RGB-D camera, streamed into shared memory (docs/camera-bridge.md)
  rate_hz: 30                   # frames per second of simulated time
  latency_ms: 21                # from capt]ike depth noise model, drawnf  prerame
  ves.segment: /foresight-camera    # rB_m is r4)
time:
  mode: lockstep                # lockstep (one period per controbot.yaml'soller request) or wall_clock
  clock_segment: /fore
# misss