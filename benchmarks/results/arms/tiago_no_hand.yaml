name: tiago_no_hand
description: Written by ravs-joint add-robot from tiago_no_hand
urdf: tiago_no_hand
ee_frame: wrist_ft_tool_link
lock: {head_1_joint: 0.0, head_2_joint: 0.0, wheel_left_joint: 0.0, wheel_right_joint: 0.0}
# Camera optical frame (OpenCV: z along the optical axis) in wrist_ft_tool_link: the optical axis is
# the tool axis [1.0, 0.0, -0.0] (axis of arm_7_joint, signed by the ee frame's offset from the joint);
# 6 cm beside the flange axis, 3 cm out along it: a guess, measure yours.
camera_mount: [0.03, -0.06, -0.0, 3.1415926536, 1.5707963268, 3.1415926536]   # x y z (m), roll pitch yaw (rad), R = Rz(yaw) Ry(pitch) Rx(roll)
# Found by IK: camera 0.25 m above the table point (0.592, 0.000, 0.000) m, at (0.592, -0.000, 0.250) m,
# tilt 0.0005 deg from straight down, 6x8 LOCAL camera Jacobian condition number 6.8, every joint >= 0.17 from a limit, the +-70 mm / +-25 deg region reached.
home_q: [0.1664921164, 1.5383183404, -1.192919039, -2.9196083775, 0.3653731806, 1.6917491572, 0.7384600159, 0.7949987151]
T_R: 0.002
joints: {}
default_limits: true
limits_source: >
  Positions and velocities come from the URDF (tiago_no_hand.urdf). Joints without them get the
  documented defaults (default_limits: true): acceleration 2 x velocity (rad/s^2), jerk 10 x
  acceleration (rad/s^3): confirm against the maker's data before running a real arm. T_R and the
  Cartesian camera-twist limits are the packaged robot_defaults.
cartesian:
  v_max: 0.05
  a_max: 0.5
  j_max: 10.0
  w_max: 0.5
  alpha_max: 3.0
  zeta_max: 30.0
