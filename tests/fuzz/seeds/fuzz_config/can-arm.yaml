# sketchbot robot set-up: an EXAMPLE arm of three MIT-protocol actuators on a CAN bus.
#
# Same structure as the NAO arm's reduced model: a yaw joint at the shoulder, then two parallel
# joints (shoulder and elbow) moving the pen in a vertical plane. The joints take the reduced
# model's roles by their places in the chain (docs/config-format.md), under their own names;
# there is no elbow yaw or wrist yaw.
#
# EXAMPLE, not a measured robot:
#   geometry            a 20 cm upper arm and 15 cm forearm on a 10 cm shoulder post
#   actuators           CubeMars AK80-9 in MIT mode (P ±12.5 rad, V ±50 rad/s, T ±18 N·m;
#                       the CubeMars AK manual; docs/can.md), output shaft = joint (gear 1)
#   sim                 link inertias and the arm's weight, roughly; for sketch-sim
#   PID, calibration    PLACEHOLDER
version: 1
name: can-arm-example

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
  - name: base_yaw                  # the yaw joint of the reduced model (its shoulder pitch)
    limits_rad: [-1.5, 1.5]
    max_speed_rad_s: 6.0
    pid: {kp: 5.0, ki: 50.0, kd: 0.0, integral_limit: 3.0, output_limit: 12.0, derivative_cutoff_hz: 40}
    impedance: {kp: 100.0, kd: 3.9}   # the actuator's own law: about 41 rad/s, damping 0.8
    can_id: 1
    can_reply_id: 0
    actuator: &ak80_9
      {model: AK80-9, variant: cubemars, position_rad: [-12.5, 12.5], velocity_rad_s: [-50, 50], torque_nm: [-18, 18]}
    sim: {inertia_kg_m2: 0.06, viscous_nm_s_rad: 0.2, coulomb_nm: 0.05, torque_limit_nm: 18, encoder_counts_per_rev: 16384, initial_rad: 0.8}
  - name: shoulder                  # parallel to the elbow (the model's shoulder roll)
    limits_rad: [-1.4, 0.3]
    max_speed_rad_s: 6.0
    pid: {kp: 5.0, ki: 50.0, kd: 0.0, integral_limit: 3.0, output_limit: 15.0, derivative_cutoff_hz: 40}
    impedance: {kp: 100.0, kd: 3.9}
    can_id: 2
    can_reply_id: 0
    actuator: *ak80_9
    sim: {inertia_kg_m2: 0.06, viscous_nm_s_rad: 0.2, coulomb_nm: 0.05, torque_limit_nm: 18, encoder_counts_per_rev: 16384, initial_rad: -0.3}
  - name: elbow                     # the model's elbow roll
    limits_rad: [0.05, 2.4]
    max_speed_rad_s: 6.0
    pid: {kp: 2.0, ki: 20.0, kd: 0.0, integral_limit: 1.5, output_limit: 10.0, derivative_cutoff_hz: 40}
    impedance: {kp: 35.0, kd: 1.3}
    can_id: 3
    can_reply_id: 0
    actuator: *ak80_9
    sim: {inertia_kg_m2: 0.02, viscous_nm_s_rad: 0.1, coulomb_nm: 0.03, torque_limit_nm: 18, gravity_nm: 0.5, gravity_zero_rad: 1.5708, encoder_counts_per_rev: 16384, initial_rad: 1.0}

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
  period_s: 0.01
  priority: 80
  cpu: 1
  lock_memory: true
  on_permission_denied: refuse      # a real arm does not run without real-time settings
  clock: real

backend:
  type: socketcan
  interface: can0
  silent_cycles: 5
  reply_timeout_s: 0.002            # per slot; three actuators share reply id 0: three slots
  bitrate_bit_s: 1000000

tool:
  pen_offset_m: [0.0, 0.0, 0.0]
