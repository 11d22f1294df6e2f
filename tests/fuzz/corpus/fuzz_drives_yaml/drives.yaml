# Default CAN bus: a UR5e-geometry arm (six CiA 402 axes in cyclic synchronous position mode)
# and a 2F-85-like gripper (CiA 402 profile position), 1 Mbit/s, 250 Hz. Static PDO mappings:
# the drives carry the same mappings (drive emulators read this file). See docs/drivers.md.
bus:
  bitrate_bps: 1000000
  cycle_rate_hz: 250
  sync_cob_id: 0x080
  sdo_timeout_ms: 100
arm:
  tool_length_m: 0.174
nodes:
  - name: shoulder_pan
    node_id: 1
    role: arm_axis
    joint: 0
    max_velocity_rad_s: 2.0
    max_acceleration_rad_s2: 6.0
    rpdo: [{cob_id: 0x201, map: [controlword, target_position]}]
    tpdo: [{cob_id: 0x181, map: [statusword, position_actual]}]
  - name: shoulder_lift
    node_id: 2
    role: arm_axis
    joint: 1
    max_velocity_rad_s: 2.0
    max_acceleration_rad_s2: 6.0
    rpdo: [{cob_id: 0x202, map: [controlword, target_position]}]
    tpdo: [{cob_id: 0x182, map: [statusword, position_actual]}]
  - name: elbow
    node_id: 3
    role: arm_axis
    joint: 2
    position_limits_rad: [-3.14159, 3.14159]
    max_velocity_rad_s: 2.0
    max_acceleration_rad_s2: 6.0
    rpdo: [{cob_id: 0x203, map: [controlword, target_position]}]
    tpdo: [{cob_id: 0x183, map: [statusword, position_actual]}]
  - name: wrist_1
    node_id: 4
    role: arm_axis
    joint: 3
    max_velocity_rad_s: 3.0
    max_acceleration_rad_s2: 8.0
    rpdo: [{cob_id: 0x204, map: [controlword, target_position]}]
    tpdo: [{cob_id: 0x184, map: [statusword, position_actual]}]
  - name: wrist_2
    node_id: 5
    role: arm_axis
    joint: 4
    max_velocity_rad_s: 3.0
    max_acceleration_rad_s2: 8.0
    rpdo: [{cob_id: 0x205, map: [controlword, target_position]}]
    tpdo: [{cob_id: 0x185, map: [statusword, position_actual]}]
  - name: wrist_3
    node_id: 6
    role: arm_axis
    joint: 5
    max_velocity_rad_s: 3.0
    max_acceleration_rad_s2: 8.0
    rpdo: [{cob_id: 0x206, map: [controlword, target_position]}]
    tpdo: [{cob_id: 0x186, map: [statusword, position_actual]}]
  - name: gripper
    node_id: 7
    role: gripper
    stroke_mm: 85
    rated_force_n: 235
    profile_velocity_mm_s: 150
    rpdo: [{cob_id: 0x207, map: [controlword, target_position, max_torque]}]
    tpdo: [{cob_id: 0x187, map: [statusword, position_actual, torque_actual]}]
