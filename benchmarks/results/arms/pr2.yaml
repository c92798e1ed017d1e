name: pr2
description: Written by ravs-joint add-robot from pr2
urdf: pr2
ee_frame: l_gripper_tool_frame
lock: {head_pan_joint: 0.0, head_tilt_joint: 0.0, l_gripper_l_finger_joint: 0.0, l_gripper_l_finger_tip_joint: 0.0, l_gripper_l_parallel_root_joint: 0.0, l_gripper_r_finger_joint: 0.0, l_gripper_r_finger_tip_joint: 0.0, l_gripper_r_parallel_root_joint: 0.0, laser_tilt_mount_joint: 0.0, r_shoulder_pan_joint: 0.0, r_shoulder_lift_joint: 0.0, r_upper_arm_roll_joint: 0.0, r_elbow_flex_joint: 0.0, r_forearm_roll_joint: 0.0, r_wrist_flex_joint: 0.0, r_wrist_roll_joint: 0.0, r_gripper_l_finger_joint: 0.0, r_gripper_l_finger_tip_joint: 0.0, r_gripper_l_parallel_root_joint: 0.0, r_gripper_r_finger_joint: 0.0, r_gripper_r_finger_tip_joint: 0.0, r_gripper_r_parallel_root_joint: 0.0}
# Camera optical frame (OpenCV: z along the optical axis) in l_gripper_tool_frame: the optical axis is
# the tool axis [1.0, 0.0, 0.0] (axis of l_wrist_roll_joint, signed by the ee frame's offset from the joint);
# 6 cm beside the flange axis, 3 cm out along it: a guess, measure yours.
camera_mount: [0.03, -0.06, 0.0, 0.0, 1.5707963268, 0.0]   # x y z (m), roll pitch yaw (rad), R = Rz(yaw) Ry(pitch) Rx(roll)
# Found by IK: camera 0.25 m above the table point (0.318, 0.000, -0.012) m, at (0.318, 0.000, 0.238) m,
# tilt 0.0005 deg from straight down, 6x8 LOCAL camera Jacobian condition number 7.4, every joint >= 0.13 from a limit, the +-70 mm / +-25 deg region reached.
home_q: [0.1301466705, 0.0779660383, 0.8345241657, 1.9536408361, -1.1201200668, 2.3010332443, -0.9901639228, -2.0437494825]
T_R: 0.002
joints: {}
default_limits: true
limits_source: >
  Positions and velocities come from the URDF (pr2.urdf). Joints without them get the documented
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
