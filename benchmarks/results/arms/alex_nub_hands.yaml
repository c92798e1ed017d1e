name: alex_nub_hands
description: Written by ravs-joint add-robot from alex_nub_hands
urdf: alex_nub_hands
ee_frame: LeftWristRollLink
lock: {LeftGripperYaw: 0.0, NeckYaw: 0.0, NeckPitch: 0.0, RightShoulderPitch: 0.0, RightShoulderRoll: 0.0, RightShoulderYaw: 0.0, RightElbowPitch: 0.0, RightWristYaw: 0.0, RightWristRoll: 0.0, RightGripperYaw: 0.0}
# Camera optical frame (OpenCV: z along the optical axis) in LeftWristRollLink: the optical axis is
# the tool axis [1.0, 0.0, 0.0] (axis of LeftWristRoll, signed by the joint's own axis (no offset along it: check the sign));
# 6 cm beside the flange axis, 3 cm out along it: a guess, measure yours.
camera_mount: [0.03, -0.06, 0.0, 0.0, 1.5707963268, 0.0]   # x y z (m), roll pitch yaw (rad), R = Rz(yaw) Ry(pitch) Rx(roll)
# Found by IK: camera 0.25 m above the table point (0.598, 0.000, 0.000) m, at (0.598, 0.000, 0.250) m,
# tilt 0.0005 deg from straight down, 6x9 LOCAL camera Jacobian condition number 7.0, every joint >= 0.30 from a limit, the +-70 mm / +-25 deg region reached.
home_q: [-0.3458749626, -0.101323074, 0.3874311804, -1.2219876792, 0.6567639279, -0.5825631246, -1.2263416096, -2.3146893011, -0.5451948971]
T_R: 0.002
joints: {}
default_limits: true
limits_source: >
  Positions and velocities come from the URDF (alex_nub_hands.urdf). Joints without them get the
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
