name: centauro
description: Written by ravs-joint add-robot from centauro
urdf: centauro
ee_frame: arm1_8
lock: {hip_yaw_1: 0.0, hip_pitch_1: 0.0, knee_pitch_1: 0.0, ankle_pitch_1: 0.0, ankle_yaw_1: 0.0, j_wheel_1: 0.0, hip_yaw_2: 0.0, hip_pitch_2: 0.0, knee_pitch_2: 0.0, ankle_pitch_2: 0.0, ankle_yaw_2: 0.0, j_wheel_2: 0.0, hip_yaw_3: 0.0, hip_pitch_3: 0.0, knee_pitch_3: 0.0, ankle_pitch_3: 0.0, ankle_yaw_3: 0.0, j_wheel_3: 0.0, hip_yaw_4: 0.0, hip_pitch_4: 0.0, knee_pitch_4: 0.0, ankle_pitch_4: 0.0, ankle_yaw_4: 0.0, j_wheel_4: 0.0, j_arm2_1: 0.0, j_arm2_2: -1.7198, j_arm2_3: 0.0, j_arm2_4: 0.0, j_arm2_5: 0.0, j_arm2_6: 0.0, d435_head_joint: 0.0, velodyne_joint: 0.0}
# Camera optical frame (OpenCV: z along the optical axis) in arm1_8: the optical axis is
# the tool axis [0.0, -1.0, 0.0] (axis of j_arm1_6, signed by the ee frame's offset from the joint);
# 6 cm beside the flange axis, 3 cm out along it: a guess, measure yours.
camera_mount: [-0.06, -0.03, 0.0, 3.1415926536, 1.5707963268, 1.5707963268]   # x y z (m), roll pitch yaw (rad), R = Rz(yaw) Ry(pitch) Rx(roll)
# Found by IK: camera 0.25 m above the table point (0.847, 0.000, 0.168) m, at (0.847, 0.000, 0.418) m,
# tilt 0.0000 deg from straight down, 6x7 LOCAL camera Jacobian condition number 11.6, every joint >= 0.77 from a limit, the +-70 mm / +-25 deg region reached.
home_q: [-0.4531229251, -0.5088298034, 1.7862517972, -0.4858335119, -1.6961525693, 0.2119216769, -0.1463049449]
T_R: 0.002
joints: {}
default_limits: true
limits_source: >
  Positions and velocities come from the URDF (centauro.urdf). Joints without them get the documented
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
