# sketchbot robot set-up: the right arm of a real NAO V4/V5 through the DCM (docs/config-format.md, docs/nao.md).
#
# The right arm of a NAO H25 V4/V5 (NAOqi 2.1), driven through the DCM from inside NAOqi:
# the sketchbot module's preProcess sends the newest command as one timed setAlias on a position
# and a hardness alias; postProcess hands the sensors to the loop, 10 ms per cycle. Stop
# ALMotion first (docs/nao.md). The naoqi link needs the NAOqi C++ SDK build; the fake link
# (backend.dcm.link: fake) runs the same backend against the in-process DCM fake.
#
# Where the numbers come from:
#   MEASURED/OFFICIAL  geometry, joint limits, no-load speeds: NAO H25 documentation and the
#                      ros-naoqi nao_description URDF (see docs/kinematics.md)
#   DERIVED            the drawing region and table placement: computed with the exact reduced
#                      model and the joint limits (every point of the region, and 1 cm above it,
#                      is reachable with >= 0.079 rad to spare; x >= 0.065 m keeps it in front
#                      of the chest). Script-free check: tests/config_test.cpp.
#   PLACEHOLDER        PID gains, stiffness, the stiffness ramp: not measured on any robot.
#   PLACEHOLDER        calibration: the nominal placement below, not fitted from point pairs.
version: 1
name: nao-v5-right-arm-dcm

arm:
  model: nao_right_arm_reduced      # exact reduced 3-DOF (l1 = 106.066 mm with the δ offset)
  geometry_m:                       # OFFICIAL
    shoulder_offset_y: 0.098
    shoulder_offset_z: 0.100
    upper_arm_length: 0.105
    elbow_offset_y: 0.015
    lower_arm_length: 0.05595
    hand_offset_x: 0.05775

# Chain order. Limits and speeds OFFICIAL (V5 URDF; V6 uses the same joint set; the V6 values
# are not independently verified). pid and stiffness PLACEHOLDER: NAO's servos close the
# position loop themselves; the host PID adds a small correction (rad per rad of error) that
# integrates away the sag under load. Measure on the robot and tune.
joints:
  - name: RShoulderPitch
    limits_rad: [-2.0857, 2.0857]
    max_speed_rad_s: 8.27
    pid: {kp: 0.2, ki: 1.0, kd: 0.0, integral_limit: 0.05, output_limit: 0.1, derivative_cutoff_hz: 20}
    stiffness: 0.8                  # PLACEHOLDER
  - name: RShoulderRoll
    limits_rad: [-1.3265, 0.3142]
    max_speed_rad_s: 7.19
    pid: {kp: 0.2, ki: 1.0, kd: 0.0, integral_limit: 0.05, output_limit: 0.1, derivative_cutoff_hz: 20}
    stiffness: 0.8                  # PLACEHOLDER
  - name: RElbowYaw
    limits_rad: [-2.0857, 2.0857]
    max_speed_rad_s: 8.27
    hold_rad: 0.0                   # the reduced model is exact only at RElbowYaw = 0
    pid: {kp: 0.2, ki: 1.0, kd: 0.0, integral_limit: 0.05, output_limit: 0.1, derivative_cutoff_hz: 20}
    stiffness: 0.6                  # PLACEHOLDER
  - name: RElbowRoll
    limits_rad: [0.0349, 1.5446]
    max_speed_rad_s: 7.19
    pid: {kp: 0.2, ki: 1.0, kd: 0.0, integral_limit: 0.05, output_limit: 0.1, derivative_cutoff_hz: 20}
    stiffness: 0.8                  # PLACEHOLDER
  - name: RWristYaw
    limits_rad: [-1.8239, 1.8239]
    max_speed_rad_s: 24.6
    hold_rad: 0.0                   # does not move a pen on the forearm axis
    pid: {kp: 0.2, ki: 1.0, kd: 0.0, integral_limit: 0.05, output_limit: 0.1, derivative_cutoff_hz: 20}
    stiffness: 0.5                  # PLACEHOLDER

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

loop:
  period_s: 0.01                    # the interface's own cycle; the loop runs on its ticks
  priority: 50                      # SCHED_FIFO on the robot (needs CAP_SYS_NICE or root)
  cpu: -1
  lock_memory: true
  on_permission_denied: warn
  clock: real                       # the interface paces the loop (its backend has hardware pacing)
  overrun: {fault_after: 5, window_cycles: 100}

safety:
  # The arm's rest (DERIVED, see docs/nao.md "Safe states"): pen lifted, the arm lowered beside
  # the body, behind the table's edge, where gravity holds it still once the stiffness is off.
  # A drawing's end and every controlled stop go there before the stiffness ramps down.
  # On the way: fold the elbow where the arm stands (the hand rises off the paper and comes in),
  # swing the folded arm down behind the table's edge, then open it to rest. A straight move
  # would pass 30-55 mm under the paper: sketchd's preflight checks the way from every point.
  rest_via:
    - {RElbowRoll: 1.54}
    - {RShoulderPitch: 1.20, RShoulderRoll: -0.20, RElbowYaw: 0.0, RElbowRoll: 1.54, RWristYaw: 0.0}
  rest_pose: {RShoulderPitch: 1.45, RShoulderRoll: -0.10, RElbowYaw: 0.0, RElbowRoll: 0.30, RWristYaw: 0.0}
  stiffness_ramp_down_s: 2.0        # then the stiffness ramps to 0 over this (as B-Human sits down)
  fault_hold_stiffness: 0.4         # from at most this: where the controller could not move the
                                    # arm (a sensor fault), it is set down where it stands
  feedback_timeout_cycles: 2        # below missed_packets_fault: two DCM cycles without fresh
                                    # sensors stop the drawing before the backend's fault

backend:
  type: nao
  interface: dcm
  stiffness_ramp_s: 1.0             # PLACEHOLDER: the ramp up on activate (down: safety)
  missed_packets_fault: 3           # 3 DCM cycles (30 ms) without sensors: fault (as B-Human)
  other_joints: {}                  # e.g. {HeadYaw: 0.3} to hold the head; default limp
  joint_offsets_rad: {}             # per robot, e.g. {RShoulderPitch: 0.012}: encoder minus true angle
  command_latency_s: 0.010           # ESTIMATE: one cycle from command to motion; targets lead by it
  gravity_feedforward:              # targets biased by -gravity torque / servo gain (docs/nao.md)
    servo_gain_nm_rad: [13.29, 17.83, 15.47, 15.32, 4.075]  # ESTIMATE: stall torque at 0.1 rad
    pen_mass_kg: 0.010              # the pen at the tool point
  dcm:
    link: naoqi                     # the real DCM (needs the SDK build); fake for tests

tool:
  pen_offset_m: [0.0, 0.0, 0.0]     # pen tip on the forearm axis at HandOffsetX
