# The simulated robot's configuration (foresight sim-hil, and foresight run --sim --sim-config).
# Paths are relative to this file; units are in the key names. The controller's side is
# robot.yaml: both must name the same drives.yaml, and world.home_B_m is robot.yaml's
# mission.home_B_m (where the arm powers up).
devices: drives.yaml            # the CANopen devices the emulators play
world:
  collision_margin_mm: 1.0      # the published tightness (neighbours touch)
  gripper_force_n: 40           # per pad
  home_B_m: [0.45, 0.0, 0.30]   # the tool point at power-up
camera:                         # the RGB-D camera, streamed into shared memory (docs/camera-bridge.md)
  rate_hz: 30                   # frames per second of simulated time
  latency_ms: 20                # from capture to the frame's publication (below 1000 / rate_hz)
  depth_noise: true             # the D435-like depth noise model, drawn per frame
  segment: /foresight-camera    # robot.yaml's camera.segment
  slots: 4                      # ring slots (2..64)
time:
  mode: lockstep                # lockstep (one period per controller request) or wall_clock
  clock_segment: /foresight-sim-clock
  controller_silence_ms: 500    # lockstep: a controller silent this long is not waited for
can:                            # CAN over UDP (cannelloni format) to the controller
  udp_local_port: 20000
  udp_remote: 127.0.0.1
  udp_remote_port: 20001        # foresight run --can udp listens here
