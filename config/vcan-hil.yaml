# sketchbot robot set-up: the hardware-in-the-loop test arm on vcan0 (tests/hil/, docs/hil.md).
#
# The example CAN arm of config/can-arm.yaml, with three actuator firmwares on one bus so the
# HIL run covers every reply variant and both reply-id layouts: RShoulderPitch (CubeMars) and
# RShoulderRoll (Katz) share reply id 0 and are polled in two slots; RElbowRoll (Damiao, status
# nibble in byte 0) answers on its own id 0x013. sketch-sim plays the actuators from the sim
# blocks; the backend and the loop run on the real clock.
#
# Below, the can-arm.yaml notes:
#
# Same structure as the NAO arm's reduced model: a yaw joint at the shoulder, then two parallel
# joints (shoulder and elbow) moving the pen in a vertical plane. The joints take the reduced
# model's roles and names (docs/config-format.md); there is no elbow yaw or wrist yaw.
#
# EXAMPLE, not a measured robot:
#   geometry            a 20 cm upper arm and 15 cm forearm on a 10 cm shoulder post
#   actuators           CubeMars AK80-9 in MIT mode (P ±12.5 rad, V ±50 rad/s, T ±18 N·m;
#                       the CubeMars AK manual; docs/can.md), output shaft = joint (gear 1)
#   sim                 link inertias and the arm's weight, roughly; for sketch-sim
#   PID, calibration    PLACEHOLDER
version: 1
name: vcan-hil-arm

arm:
  model: nao_right_arm_reduced      # yaw + planar two-link
  geometry_m:
    shoulder_offset_y: 0.05
    shoulder_offset_z: 0.10
    upper_arm_length: 0.20
    elbow_offset_y: 0.01
    lower_arm_length: 0.12
    hand_offset_x: 0.03

joints:
  - name: RShoulderPitch            # the yaw joint of the reduced model
    limits_rad: [-1.5, 1.5]
    max_speed_rad_s: 6.0
    pid: {kp: 5.0, ki: 50.0, kd: 0.0, integral_limit: 3.0, output_limit: 12.0, derivative_cutoff_hz: 40}
    impedance: {kp: 100.0, kd: 3.9}   # the actuator's own law: about 41 rad/s, damping 0.8
    can_id: 1
    can_reply_id: 0
    actuator: &ak80_9
      {model: AK80-9, variant: cubemars, position_rad: [-12.5, 12.5], velocity_rad_s: [-50, 50], torque_nm: [-18, 18]}
    sim: {inertia_kg_m2: 0.06, viscous_nm_s_rad: 0.2, coulomb_nm: 0.05, torque_limit_nm: 18, encoder_counts_per_rev: 16384, initial_rad: 0.8}
    model: {inertia_kg_m2: 0.06, viscous_nm_s_rad: 0.2, coulomb_nm: 0.05}   # PLACEHOLDER: the sim block's numbers
  - name: RShoulderRoll             # shoulder, parallel to the elbow
    limits_rad: [-1.4, 0.3]
    max_speed_rad_s: 6.0
    pid: {kp: 5.0, ki: 50.0, kd: 0.0, integral_limit: 3.0, output_limit: 15.0, derivative_cutoff_hz: 40}
    impedance: {kp: 100.0, kd: 3.9}
    can_id: 2
    can_reply_id: 0
    actuator:                       # Katz firmware defaults (I_MAX 40 A, KT = GR = 1)
      {model: katz-default, variant: katz, position_rad: [-12.5, 12.5], velocity_rad_s: [-65, 65], torque_nm: [-40, 40]}
    sim: {inertia_kg_m2: 0.06, viscous_nm_s_rad: 0.2, coulomb_nm: 0.05, torque_limit_nm: 18, encoder_counts_per_rev: 16384, initial_rad: -0.3}
    model: {inertia_kg_m2: 0.06, viscous_nm_s_rad: 0.2, coulomb_nm: 0.05}   # PLACEHOLDER: the sim block's numbers
  - name: RElbowRoll                # elbow
    limits_rad: [0.05, 2.4]
    max_speed_rad_s: 6.0
    pid: {kp: 2.0, ki: 20.0, kd: 0.0, integral_limit: 1.5, output_limit: 10.0, derivative_cutoff_hz: 40}
    impedance: {kp: 35.0, kd: 1.3}
    can_id: 3
    can_reply_id: 0x013
    actuator:                       # Damiao 4340
      {model: DM4340, variant: damiao, position_rad: [-12.5, 12.5], velocity_rad_s: [-10, 10], torque_nm: [-28, 28]}
    sim: {inertia_kg_m2: 0.02, viscous_nm_s_rad: 0.1, coulomb_nm: 0.03, torque_limit_nm: 18, gravity_nm: 0.5, gravity_zero_rad: 1.5708, encoder_counts_per_rev: 16384, initial_rad: 1.0}
    model: {inertia_kg_m2: 0.02, viscous_nm_s_rad: 0.1, coulomb_nm: 0.03, gravity_nm: 0.5, gravity_zero_rad: 1.5708}   # PLACEHOLDER: the sim block's numbers

table:
  region_m: {x: [0.0, 0.12], y: [0.0, 0.08]}
  drawing_height_m: 0.0
  pen_up_lift_m: 0.01

calibration:                        # PLACEHOLDER nominal placement
  table_to_robot:
    - [0.0, 1.0, 0.0, 0.14]
    - [-1.0, 0.0, 0.0, -0.02]
    - [0.0, 0.0, 1.0, -0.05]

# The reference's rates in the command (docs/config-format.md, "feedforward"): a 15 ms lead
# (the reading's one-cycle age, half the cycle a command is held) and the joints' model torques.
# PLACEHOLDER: the models are the sim blocks' own numbers, not measured.
feedforward: {lead_s: 0.015, inertia: 1.0, friction: 1.0, gravity: 1.0}

loop:
  period_s: 0.01
  priority: 0                       # inside user-mode Linux: protocol tests, not timing
  cpu: -1
  lock_memory: false
  on_permission_denied: warn
  clock: real
  overrun: {fault_after: 50, window_cycles: 100}   # inside user-mode Linux cycles run late

backend:
  type: socketcan
  interface: vcan0
  silent_cycles: 5
  reply_timeout_s: 0.004            # per slot (two: reply id 0 is shared by two joints), so 8 ms of
                                    # the 10 ms period at most. Generous: inside user-mode Linux a
                                    # reply can take milliseconds to be scheduled; on a real bus it
                                    # comes in about 0.3 ms
  bitrate_bit_s: 1000000

tool:
  pen_offset_m: [0.0, 0.0, 0.0]
