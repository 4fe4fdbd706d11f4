# sketchbot robot set-up: the default simulated arm (docs/config-format.md).
#
# The right arm of a NAO H25 (V4/V5; V6 has the same arm), simulated by the loopback backend's
# MIT-protocol actuators on the in-process CAN bus, on a virtual clock so runs finish in seconds.
#
# Where the numbers come from:
#   MEASURED/OFFICIAL  geometry, joint limits, no-load speeds: NAO H25 documentation and the
#                      ros-naoqi nao_description URDF (see docs/kinematics.md)
#   DERIVED            the drawing region and table placement: computed with the exact reduced
#                      model and the joint limits (every point of the region, and 1 cm above it,
#                      is reachable with >= 0.079 rad to spare; x >= 0.065 m keeps it in front
#                      of the chest). Script-free check: tests/config_test.cpp.
#   PLACEHOLDER        PID gains, CAN ids: not measured on any robot; chosen for the simulator.
#   PLACEHOLDER        calibration: the nominal placement below, not fitted from point pairs.
version: 1
name: nao-right-arm-loopback

arm:
  model: nao_right_arm_reduced      # exact reduced 3-DOF (l1 = 106.066 mm with the δ offset)
  geometry_m:                       # OFFICIAL
    shoulder_offset_y: 0.098
    shoulder_offset_z: 0.100
    upper_arm_length: 0.105
    elbow_offset_y: 0.015
    lower_arm_length: 0.05595
    hand_offset_x: 0.05775

# Chain order. Limits and speeds OFFICIAL; pid, impedance, can ids, actuators and sim PLACEHOLDER
# (effort backend: kp in N·m/rad, kd in N·m·s/rad, limits in N·m). The actuators' own impedance
# law (MIT kp/kd, about 45 rad/s and damping 0.8 on the sim blocks' inertias) does the quick
# work; the host PID, one cycle behind over CAN, adds a gentle correction and integrates away
# gravity, friction and the half-LSB zero bias. The sim blocks are rough NAO-sized
# links: inertia at the joint, viscous and Coulomb friction, the arm's weight on the shoulder
# pitch (about 0.3 kg at 8 cm), 12-bit encoders like NAO's magnetic rotary encoders.
joints:
  - name: RShoulderPitch
    limits_rad: [-2.0857, 2.0857]
    max_speed_rad_s: 8.27
    pid: {kp: 1.0, ki: 20.0, kd: 0.0, integral_limit: 0.6, output_limit: 2.0, derivative_cutoff_hz: 40}
    impedance: {kp: 8.0, kd: 0.3}
    can_id: 1
    can_reply_id: 0
    actuator: &sim_actuator          # PLACEHOLDER: ranges of a CubeMars AK60-6 (docs/can.md)
      {model: AK60-6, variant: cubemars, position_rad: [-12.5, 12.5], velocity_rad_s: [-45, 45], torque_nm: [-15, 15]}
    sim: {inertia_kg_m2: 0.004, viscous_nm_s_rad: 0.02, coulomb_nm: 0.003, torque_limit_nm: 2.0, gravity_nm: 0.24, gravity_zero_rad: 1.5708, encoder_counts_per_rev: 4096, initial_rad: 1.0}
    model: {inertia_kg_m2: 0.004, viscous_nm_s_rad: 0.02, coulomb_nm: 0.003, gravity_nm: 0.24, gravity_zero_rad: 1.5708}   # PLACEHOLDER: the sim block's numbers
  - name: RShoulderRoll
    limits_rad: [-1.3265, 0.3142]
    max_speed_rad_s: 7.19
    pid: {kp: 1.0, ki: 20.0, kd: 0.0, integral_limit: 0.6, output_limit: 2.0, derivative_cutoff_hz: 40}
    impedance: {kp: 8.0, kd: 0.3}
    can_id: 2
    can_reply_id: 0
    actuator: *sim_actuator
    sim: {inertia_kg_m2: 0.004, viscous_nm_s_rad: 0.02, coulomb_nm: 0.003, torque_limit_nm: 2.0, encoder_counts_per_rev: 4096, initial_rad: -0.3}
    model: {inertia_kg_m2: 0.004, viscous_nm_s_rad: 0.02, coulomb_nm: 0.003}   # PLACEHOLDER: the sim block's numbers
  - name: RElbowYaw
    limits_rad: [-2.0857, 2.0857]
    max_speed_rad_s: 8.27
    hold_rad: 0.0                   # the reduced model is exact only at RElbowYaw = 0
    pid: {kp: 0.25, ki: 5.0, kd: 0.0, integral_limit: 0.3, output_limit: 1.0, derivative_cutoff_hz: 40}
    impedance: {kp: 2.0, kd: 0.07}
    can_id: 3
    can_reply_id: 0
    actuator: *sim_actuator
    sim: {inertia_kg_m2: 0.001, viscous_nm_s_rad: 0.01, coulomb_nm: 0.002, torque_limit_nm: 1.0, encoder_counts_per_rev: 4096}
    model: {inertia_kg_m2: 0.001, viscous_nm_s_rad: 0.01, coulomb_nm: 0.002}   # PLACEHOLDER: the sim block's numbers
  - name: RElbowRoll
    limits_rad: [0.0349, 1.5446]
    max_speed_rad_s: 7.19
    pid: {kp: 0.25, ki: 5.0, kd: 0.0, integral_limit: 0.5, output_limit: 1.5, derivative_cutoff_hz: 40}
    impedance: {kp: 2.0, kd: 0.07}
    can_id: 4
    can_reply_id: 0
    actuator: *sim_actuator
    sim: {inertia_kg_m2: 0.001, viscous_nm_s_rad: 0.01, coulomb_nm: 0.002, torque_limit_nm: 1.5, encoder_counts_per_rev: 4096, initial_rad: 0.8}
    model: {inertia_kg_m2: 0.001, viscous_nm_s_rad: 0.01, coulomb_nm: 0.002}   # PLACEHOLDER: the sim block's numbers
  - name: RWristYaw
    limits_rad: [-1.8239, 1.8239]
    max_speed_rad_s: 24.6
    hold_rad: 0.0                   # does not move a pen on the forearm axis
    pid: {kp: 0.05, ki: 1.0, kd: 0.0, integral_limit: 0.2, output_limit: 0.5, derivative_cutoff_hz: 40}
    impedance: {kp: 0.4, kd: 0.014}
    can_id: 5
    can_reply_id: 0
    actuator: *sim_actuator
    sim: {inertia_kg_m2: 0.0002, viscous_nm_s_rad: 0.005, coulomb_nm: 0.001, torque_limit_nm: 0.5, encoder_counts_per_rev: 4096}
    model: {inertia_kg_m2: 0.0002, viscous_nm_s_rad: 0.005, coulomb_nm: 0.001}   # PLACEHOLDER: the sim block's numbers

# Table frame: origin at a corner of the paper; x to the robot's right, y away from the robot,
# z up. DERIVED region: 120 x 80 mm.
table:
  region_m: {x: [0.0, 0.12], y: [0.0, 0.08]}
  drawing_height_m: 0.0
  pen_up_lift_m: 0.01

# p_robot = A·p_table + t (rows [a, b, c, t]). PLACEHOLDER nominal placement: the table corner at
# torso (0.065, -0.040, -0.050) m; table x = -torso y, table y = torso x.
calibration:
  table_to_robot:
    - [0.0, 1.0, 0.0, 0.065]
    - [-1.0, 0.0, 0.0, -0.040]
    - [0.0, 0.0, 1.0, -0.050]

# The reference's rates in the command (docs/config-format.md, "feedforward"): the command
# leads the reference by 15 ms, the age of the reading it answers (one cycle: the actuators
# reply to a command with their state before it acts) and half the cycle it is held for; the
# joints' models give the torque for the reference's acceleration, friction and the weight.
# PLACEHOLDER: the models are the sim blocks' own numbers, not measured.
feedforward: {lead_s: 0.015, inertia: 1.0, friction: 1.0, gravity: 1.0}

loop:
  period_s: 0.01                    # 100 Hz
  priority: 0                       # simulation: no SCHED_FIFO needed
  cpu: -1
  lock_memory: false
  on_permission_denied: warn
  clock: virtual                    # lock-step with the simulated actuators
  overrun: {fault_after: 5, window_cycles: 100}

backend:
  type: loopback
  bus: inprocess
  silent_cycles: 5                  # a joint silent for 5 cycles (50 ms) is the backend's fault; the
                                    # supervisor's feedback timeout (3 cycles) comes first
  reply_timeout_s: 0.0015           # per slot: 5 slots (all joints answer on id 0) x 1.5 ms fit
                                    # in 80 % of the period
  bitrate_bit_s: 1000000            # for the bus-load figure
  sim_substep_s: 0.001              # simulator RK4 sub-step (10 per cycle)

tool:
  pen_offset_m: [0.0, 0.0, 0.0]     # pen tip on the forearm axis at HandOffsetX
