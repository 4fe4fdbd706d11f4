# sketchbot robot set-up: the EXAMPLE three-joint CAN arm of config/can-arm.yaml, driven by CiA 402
# servo drives (CANopen) at node ids 1, 2, 3 on vcan0 (docs/can.md, "CANopen CiA 402"). Real
# drives, or sketch-sim --protocol cia402 playing them from the sim blocks. The same arm on the
# in-process bus: config/cia402-loopback.yaml.
#
# Each joint is a drive at a node id (1, 2, 3), in cyclic synchronous position (CSP, mode 8): the
# drive's own servo closes the position loop; the host sends a target position per cycle (RPDO1)
# after which one SYNC makes every drive apply it and answer with its statusword and position
# (TPDO1) and velocity and torque (TPDO2). The host PID adds a small correction in radians.
# The drives watch the host's heartbeat (every 20 ms) and quick-stop on their own after 50 ms
# without it.
#
# EXAMPLE, not a measured robot:
#   geometry            as config/can-arm.yaml
#   drives              65536 counts per turn at the joint (gear 1); a generic CiA 402 drive
#   sim                 the can-arm.yaml link models; the simulated drive tunes its own position
#                       loop from the inertia (60 rad/s, critically damped; docs/can.md)
#   PID, calibration    PLACEHOLDER
version: 1
name: cia402-arm

arm:
  model: nao_right_arm_reduced      # yaw + planar two-link
  geometry_m:
    shoulder_offset_y: 0.05
    shoulder_offset_z: 0.10
    upper_arm_length: 0.20
    elbow_offset_y: 0.01
    lower_arm_length: 0.12
    hand_offset_x: 0.03

# CSP is a position interface: pid works in radians on top of the drive's own servo.
joints:
  - name: base_yaw
    limits_rad: [-1.5, 1.5]
    max_speed_rad_s: 6.0
    pid: {kp: 0.0, ki: 8.0, kd: 0.0, integral_limit: 0.02, output_limit: 0.05, derivative_cutoff_hz: 40}
    node_id: 1
    counts_per_rad: 10430.378       # 65536 counts per turn
    following_error_rad: 0.1
    sim: {inertia_kg_m2: 0.06, viscous_nm_s_rad: 0.2, coulomb_nm: 0.05, torque_limit_nm: 18, encoder_counts_per_rev: 65536, initial_rad: 0.8}
  - name: shoulder
    limits_rad: [-1.4, 0.3]
    max_speed_rad_s: 6.0
    pid: {kp: 0.0, ki: 8.0, kd: 0.0, integral_limit: 0.02, output_limit: 0.05, derivative_cutoff_hz: 40}
    node_id: 2
    counts_per_rad: 10430.378
    following_error_rad: 0.1
    sim: {inertia_kg_m2: 0.06, viscous_nm_s_rad: 0.2, coulomb_nm: 0.05, torque_limit_nm: 18, encoder_counts_per_rev: 65536, initial_rad: -0.3}
  - name: elbow
    limits_rad: [0.05, 2.4]
    max_speed_rad_s: 6.0
    pid: {kp: 0.0, ki: 8.0, kd: 0.0, integral_limit: 0.02, output_limit: 0.05, derivative_cutoff_hz: 40}
    node_id: 3
    counts_per_rad: 10430.378
    following_error_rad: 0.1
    sim: {inertia_kg_m2: 0.02, viscous_nm_s_rad: 0.1, coulomb_nm: 0.03, torque_limit_nm: 18, gravity_nm: 0.5, gravity_zero_rad: 1.5708, encoder_counts_per_rev: 65536, initial_rad: 1.0}

table:
  region_m: {x: [0.0, 0.12], y: [0.0, 0.08]}
  drawing_height_m: 0.0
  pen_up_lift_m: 0.01

calibration:                        # PLACEHOLDER nominal placement
  table_to_robot:
    - [0.0, 1.0, 0.0, 0.14]
    - [-1.0, 0.0, 0.0, -0.02]
    - [0.0, 0.0, 1.0, -0.05]

loop:
  period_s: 0.01                    # 100 Hz
  priority: 80
  cpu: 1
  lock_memory: true
  on_permission_denied: warn        # a real arm: set refuse once the machine is set up for it
  clock: real
  overrun: {fault_after: 5, window_cycles: 100}

backend:
  type: socketcan
  protocol: cia402
  interface: vcan0
  mode: csp                         # cyclic synchronous position (8); cst = torque (10)
  host_node_id: 127                 # the host's heartbeat goes out on 0x77F
  host_heartbeat_ms: 20
  heartbeat_timeout_ms: 50          # each drive's consumer time for it (0x1016)
  drive_heartbeat_ms: 50            # each drive's own heartbeat (0x1017)
  drive_heartbeat_timeout_ms: 150   # the host gives up on a drive after this
  following_error_timeout_ms: 20    # 0x6066; the window is each joint's following_error_rad
  on_host_loss: quick_stop          # 0x6007 = 3: quick stop, then power off (0x605A = 2)
  silent_cycles: 5                  # the supervisor's feedback timeout (3 cycles) comes first
  reply_timeout_s: 0.002            # the TPDOs' wait after SYNC
  bitrate_bit_s: 1000000

tool:
  pen_offset_m: [0.0, 0.0, 0.0]
