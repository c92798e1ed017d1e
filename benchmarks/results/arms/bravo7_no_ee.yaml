name: bravo7_no_ee
description: Written by ravs-joint add-robot from bravo7_no_ee
urdf: bravo7_no_ee
ee_frame: end_effector_ball
lock: {}
# Camera optical frame (OpenCV: z along the optical axis) in end_effector_ball: the optical axis is
# the tool axis [1.0, 0.0, 0.0008] (axis of joint6, signed by the ee frame's offset from the joint);
# 6 cm beside the flange axis, 3 cm out along it: a guess, measure yours.
camera_mount: [0.0299999905, -0.06, 2.38898e-05, -0.0, 1.57, 0.0]   # x y z (m), roll pitch yaw (rad), R = Rz(yaw) Ry(pitch) Rx(roll)
# Found by IK: camera 0.25 m above the table point (0.420, 0.000, -0.570) m, at (0.420, -0.000, -0.320) m,
# tilt 0.0001 deg from straight down, 6x6 LOCAL camera Jacobian condition number 15.8, every joint >= 0.90 from a limit, the +-70 mm / +-25 deg region reached.
home_q: [2.9943154553, 1.5598841868, 0.9000556565, 3.1415911093, 2.4599424863, -1.4968897802]
T_R: 0.002
joints:
  joint1: {velocity: 0.5}
  joint4: {velocity: 0.5}
  joint6: {velocity: 0.5}
default_limits: true
limits_source: >
  Positions and velocities come from the URDF (bravo7_no_ee.urdf). Accelerations and jerks (and any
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
