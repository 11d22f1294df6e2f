# config/sim.yaml for the HIL run inside the emulated kernel (tests/kernel/init.sh, docs/hil.md).
# Under QEMU's TCG both processes run many times slower than on the host: the depth noise model and
# two in three rendered frames (the simulator's main costs) are left out, and a controller that
# takes wall-clock seconds to decide is still waited for. Everything else is config/sim.yaml's.
devices: drives.yaml
world:
  collision_margin_mm: 1.0
  gripper_force_n: 40
  home_B_m: [0.45, 0.0, 0.30]
camera:
  rate_hz: 10                   # config/sim.yaml: 30
  latency_ms: 20
  depth_noise: false            # config/sim.yaml: true
  segment: /foresight-camera
  slots: 4
time:
  mode: lockstep
  clock_segment: /foresight-sim-clock
  controller_silence_ms: 60000  # config/sim.yaml: 500 (the most the configuration allows)
can:                            # unused: the run is over SocketCAN (--can vcan0)
  udp_local_port: 20000
  udp_remote: 127.0.0.1
  udp_remote_port: 20001
