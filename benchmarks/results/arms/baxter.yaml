name: baxter
description: Written by ravs-joint add-robot from baxter
urdf: baxter
ee_frame: left_gripper
lock: {head_pan: 0.0, l_gripper_l_finger_joint: 0.0, l_gripper_r_finger_joint: 0.0, right_s0: 0.0, right_s1: 0.0, right_e0: 0.0, right_e1: 0.0, right_w0: 0.0, right_w1: 0.0, right_w2: 0.0, r_gripper_l_finger_joint: 0.0, r_gripper_r_finger_joint: 0.0}
# Camera optical frame (OpenCV: z along the optical axis) in left_gripper: the optical axis is
# the tool axis [0.0, -0.0, 1.0] (axis of left_w2, signed by the ee frame's offset from the joint);
# 6 cm beside the flange axis, 3 cm out along it: a guess, measure yours.
camera_mount: [0.0, -0.06, 0.03, 0.0, 0.0, 0.0]   # x y z (m), roll pitch yaw (rad), R = Rz(yaw) Ry(pitch) Rx(roll)
# Found by IK: camera 0.25 m above the table point (0.499, 0.259, -0.555) m, at (0.499, 0.259, -0.305) m,
# tilt 0.0006 deg from straight down, 6x7 LOCAL camera Jacobian condition number 9.9, every joint >= 0.67 from a limit, the +-70 mm / +-25 deg region reached.
home_q: [-0.6509352004, -0.4218413158, 0.0075724986, 1.9504668015, -0.1621600173, 0.0427424445, 0.2415067358]
T_R: 0.002
joints: {}
default_limits: true
limits_source: >
  Positions and velocities come from the URDF (baxter.urdf). Joints without them get the documented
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
