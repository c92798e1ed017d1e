name: bravo7_gripper
description: Written by ravs-joint add-robot from bravo7_gripper
urdf: bravo7_gripper
ee_frame: force_torque_sensor
lock: {bravo_finger1_joint: 0.0, bravo_finger2_joint: 0.0}
# Camera optical frame (OpenCV: z along the optical axis) in force_torque_sensor: the optical axis is
# the tool axis [-0.0, 0.0, -1.0] (axis of joint6, signed by the ee frame's offset from the joint);
# 6 cm beside the flange axis, 3 cm out along it: a guess, measure yours.
camera_mount: [-0.06, 0.0, -0.03, -3.1415926536, -0.0, 1.5707963268]   # x y z (m), roll pitch yaw (rad), R = Rz(yaw) Ry(pitch) Rx(roll)
# Found by IK: camera 0.25 m above the table point (0.383, 0.000, 0.184) m, at (0.383, 0.000, 0.434) m,
# tilt 0.0000 deg from straight down, 6x6 LOCAL camera Jacobian condition number 14.1, every joint >= 0.63 from a limit, the +-70 mm / +-25 deg region reached.
home_q: [2.9526208293, 2.8730285118, 0.8970997525, 3.1415920338, 0.6285382854, -0.1329554961]
T_R: 0.002
joints:
  joint1: {velocity: 0.5}
  joint4: {velocity: 0.5}
  joint6: {velocity: 0.5}
default_limits: true
limits_source: >
  Positions and velocities come from the URDF (bravo7_gripper.urdf). Accelerations and jerks (and any
  velocity override) come from /work/main/benchmarks/data/bravo7_velocity.yaml. Joints without them
  get the documented defaults (default_limits: true): acceleration 2 x velocity (rad/s^2), jerk 10 x
  acceleration (rad/s^3): confirm against the maker's data before running a real arm. T_R and the
  Cartesian camera-twist limits are the packaged robot_defaults.
cartesian:
  v_max: 0.05
  a_max: 0.5
  j_max: 10.0
  w_max: 0.5
  alpha_max: 3.0
  zeta_max: 30.0
