name: so101
description: SO-101 (TheRobotStudio / Hugging Face LeRobot) from example-robot-data (so101.urdf), gripper joint locked; 5 DoF.
urdf: erd:so_arm_description/urdf/so101.urdf
ee_frame: gripper_frame_link
lock: {gripper: 0.0}
camera_mount: [0.035, 0.0, -0.09, 0.0, 0.0, -1.5707963268]   # x y z (m), roll pitch yaw (rad) of the camera optical frame in ee_frame, R = Rz(yaw) Ry(pitch) Rx(roll)
home_q: [-0.0023370961, -0.1765823388, 0.4629047685, 1.2844828450, 0.0463360773]
T_R: 0.005
joints:
  shoulder_pan: {velocity: 3.0, acceleration: 10.0, jerk: 200.0}
  shoulder_lift: {velocity: 3.0, acceleration: 10.0, jerk: 200.0}
  elbow_flex: {velocity: 3.0, acceleration: 10.0, jerk: 200.0}
  wrist_flex: {velocity: 3.0, acceleration: 10.0, jerk: 200.0}
  wrist_roll: {velocity: 3.0, acceleration: 10.0, jerk: 200.0}
limits_source: >
  All five joints are Feetech STS3215 bus servos (12-bit magnetic encoder, 1:345 gear); neither TheRobotStudio nor
  Feetech publishes joint acceleration or jerk limits. The URDF velocity limit of 10 rad/s (95 rpm, a placeholder
  like its effort of 10) is about twice the servo's no-load speed (45-52 rpm, 0.22-0.19 s/60 deg, 4.7-5.4 rad/s
  depending on version and supply) and cannot be reached: it is replaced by 3.0 rad/s, well under the no-load speed,
  what the servo still keeps against the arm's gravity load and a D435 (72 g). Acceleration 10 rad/s^2 is a quarter
  of the servo's own fastest ramp (Acceleration register 254, LeRobot's setting, at 100 steps/s^2 = 8.8 deg/s^2 a
  count: 39 rad/s^2), so the servo's internal profile never clips our commands; jerk 200 rad/s^3 (full acceleration
  in 0.05 s, 10 controller cycles) gives its position loop (LeRobot's gains P 16, I 0, D 32) a smooth ramp. T_R =
  0.005 s (200 Hz): the servos have no velocity-streaming interface, so each cycle the host integrates the commanded
  velocity into Goal_Position, sync-writes it and sync-reads Present_Position at 1 Mbit/s (about 1 ms on the wire
  for five servos, plus two USB-serial round trips with the latency timer at 1 ms); 5 ms leaves margin on a
  non-real-time host and still gives 3-4 commands per 60 fps camera frame (LeRobot itself records at 30 fps). At 5
  ms the 3 rad/s limit is 0.015 rad (10 encoder counts) a cycle. The gripper joint is locked at 0.0 rad (closed).
  The ee frame gripper_frame_link is the TCP between the jaw tips, 98 mm along the approach axis from the wrist_roll
  joint and 7.9 mm off its axis; its +z is the approach axis, parallel to the wrist_roll axis (no frame name of this
  model is ambiguous: bodies, joints and fixed joints all have distinct names). The camera sits on the fixed-jaw
  side, 35 mm off the TCP axis (43 mm off the roll axis) and 90 mm back from the jaw tips (8 mm ahead of the
  wrist_roll joint), its optical axis parallel to the approach axis; yaw = -pi/2 makes image x world -y and image
  'up' point away from the base at home. Why parallel to the roll axis: with 5 joints the camera lacks one twist
  direction, the rotation about the horizontal axis in the arm's vertical plane (camera y at home: pan and roll are
  both vertical there and the three pitch joints parallel). With the optical axis along the roll axis that tilt is
  never needed: x, y and yaw, the height and the other tilt are all met exactly by the least squares with the
  default equal planner.diffik.weights (the missing direction is zero in every commanded twist, up to the URDF's
  6e-6 rad rounding), so no weight tuning is needed and nothing is given up. The price is height: looking straight
  down with the approach axis vertical needs wrist_flex = 90 deg minus the forearm's downward angle and wrist_flex
  stops at +-95 deg, so the forearm must point down and the camera cannot rise above about 0.18 m over the base
  plane (0.135 m with 0.3 rad of wrist_flex clearance). So the D435 task's working distance (0.25 m in
  tasks/dsub.yaml; 0.30 m alike) cannot be had above a table the arm stands on. Home has the camera 0.130 m above
  the base plane and 0.165 m in front of the base (y = 0), wrist_flex 0.37 rad from its limit at home and at least
  0.18 rad over the +-70 mm/+-25 deg moves (the closest joint; the others keep 0.69 rad or more); the Jacobian's
  condition number is 23 at home. For the 0.25 m working distance the table is 0.12 m below the base plane (0.17 m
  for 0.30 m): mount the SO-101 on a riser of that height or clamp it to a block at the table edge. The Cartesian
  limits below are the defaults with a_max and j_max lowered (0.5 -> 0.4 m/s^2, 10 -> 8 m/s^3) so that v_max, a_max,
  j_max together with w_max, alpha_max, zeta_max map through the camera Jacobian's pseudo-inverse to at most 0.30 of
  the joint velocity, 0.70 of the acceleration and 0.67 of the jerk limits at home and over the +-70 mm/+-25 deg
  moves (worst joint elbow_flex; the defaults would reach 0.86).
cartesian:
  v_max: 0.05   # m/s
  a_max: 0.4   # m/s^2
  j_max: 8.0   # m/s^3
  w_max: 0.5   # rad/s
  alpha_max: 3.0   # rad/s^2
  zeta_max: 30.0   # rad/s^3
