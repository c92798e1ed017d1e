name: g1
description: Written by ravs-joint add-robot from g1
urdf: g1
ee_frame: left_rubber_hand
lock: {left_hip_pitch_joint: 0.0, left_hip_roll_joint: 0.0, left_hip_yaw_joint: 0.0, left_knee_joint: 0.0, left_ankle_pitch_joint: 0.0, left_ankle_roll_joint: 0.0, right_hip_pitch_joint: 0.0, right_hip_roll_joint: 0.0, right_hip_yaw_joint: 0.0, right_knee_joint: 0.0, right_ankle_pitch_joint: 0.0, right_ankle_roll_joint: 0.0, right_shoulder_pitch_joint: 0.0, right_shoulder_roll_joint: 0.0, right_shoulder_yaw_joint: 0.0, right_elbow_joint: 0.0, right_wrist_roll_joint: 0.0, right_wrist_pitch_joint: 0.0, right_wrist_yaw_joint: 0.0}
# Camera optical frame (OpenCV: z along the optical axis) in left_rubber_hand: the optical axis is
# the tool axis [1.0, 0.0, 0.0] (axis of left_wrist_roll_joint, signed by the ee frame's offset from the wrist);
# 6 cm beside the flange axis, 3 cm out along it: a guess, measure yours.
camera_mount: [0.03, 0.0, -0.06, 1.5707963268, -0.0, 1.5707963268]   # x y z (m), roll pitch yaw (rad), R = Rz(yaw) Ry(pitch) Rx(roll)
# Found by IK: camera 0.25 m above the table point (0.326, 0.000, -0.372) m, at (0.326, 0.000, -0.122) m,
# tilt 0.0006 deg from straight down, 6x10 LOCAL camera Jacobian condition number 10.1, every joint >= 0.45 from a limit, the +-70 mm / +-25 deg region reached.
home_q: [-1.0969780739, -0.0657774627, 0.064578, -0.312955505, 0.5946423149, -1.362166566, 0.9552672621, 0.310743684, 0.019904828, -0.3673682464]
T_R: 0.002
joints: {}
default_limits: true
limits_source: >
  Positions and velocities come from the URDF (g1_29dof_rev_1_0.urdf). Joints without them get the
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
