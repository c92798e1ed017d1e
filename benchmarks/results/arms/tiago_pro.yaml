name: tiago_pro
description: Written by ravs-joint add-robot from tiago_pro
urdf: tiago_pro
ee_frame: arm_left_tool_link
lock: {wheel_front_left_joint: 0.0, wheel_front_right_joint: 0.0, wheel_rear_left_joint: 0.0, wheel_rear_right_joint: 0.0, gripper_left_finger_joint: 0.0, gripper_left_inner_finger_left_joint: 0.0, gripper_left_fingertip_left_joint: 0.0, gripper_left_inner_finger_right_joint: 0.0, gripper_left_fingertip_right_joint: 0.0, gripper_left_outer_finger_right_joint: 0.0, arm_right_1_joint: 0.0, arm_right_2_joint: 0.0, arm_right_3_joint: 0.0, arm_right_4_joint: 0.0, arm_right_5_joint: 0.0, arm_right_6_joint: 0.0, arm_right_7_joint: 0.0, gripper_right_finger_joint: 0.0, gripper_right_inner_finger_left_joint: 0.0, gripper_right_fingertip_left_joint: 0.0, gripper_right_inner_finger_right_joint: 0.0, gripper_right_fingertip_right_joint: 0.0, gripper_right_outer_finger_right_joint: 0.0, head_1_joint: 0.0, head_2_joint: 0.0}
# Camera optical frame (OpenCV: z along the optical axis) in arm_left_tool_link: the optical axis is
# the tool axis [0.0, -0.0, 1.0] (axis of arm_left_7_joint, signed by the ee frame's offset from the joint);
# 6 cm beside the flange axis, 3 cm out along it: a guess, measure yours.
camera_mount: [-0.06, -0.0, 0.03, 0.0, 0.0, -1.5707963268]   # x y z (m), roll pitch yaw (rad), R = Rz(yaw) Ry(pitch) Rx(roll)
# Found by IK: camera 0.25 m above the table point (0.350, 0.000, 0.971) m, at (0.350, 0.000, 1.221) m,
# tilt 0.0006 deg from straight down, 6x8 LOCAL camera Jacobian condition number 5.4, every joint >= 0.17 from a limit, the +-70 mm / +-25 deg region reached.
home_q: [0.1765759704, 2.9294188252, -1.7487618577, -1.961421616, -1.4483495258, -2.8923856878, 1.9859796647, 0.0871941406]
T_R: 0.002
joints: {}
default_limits: true
limits_source: >
  Positions and velocities come from the URDF (tiago_pro.urdf). Joints without them get the documented
  defaults (default_limits: true): acceleration 2 x velocity (rad/s^2), jerk 10 x acceleration
  (rad/s^3): confirm against the maker's data before running a real arm. T_R and the Cartesian
  camera-twist limits are the packaged robot_defaults.
cartesian:
  v_max: 0.05
  a_max: 0.5
  j_max: 10.0
  w_max: 0.5
  alpha_max: 3.0
  zeta_max: 30.0
