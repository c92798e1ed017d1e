# The reproduction configuration of the paper's experiments (DESIGN §6): the default of
# `ravs-joint bench paper`, the same for every planner (joint, cartesian, ibvs).
#
# The paper gives no v_max, a_max, j_max, U_r, U_phi or N. They are chosen here once, so that the
# paper's own Cartesian planner reproduces its published times on UR5e + D435 with the dsub
# (Table II: t_r 1.36 / 1.30 s small, 2.49 / 2.49 s large; t_phi 0.59 / 0.53 s small, 0.93 / 0.95 s
# large). How: t_r has two parts, a cruise at v_max over the distance outside the vicinity U_r,
# and an approach inside it with the rate v_max / U_r (eq. 2: the normalized direction falls
# linearly there). The paper's large-minus-small difference (1.16 s for the extra 35 mm) fixes
# the cruise, v_max = 0.03 m/s; the small set's 1.3 s then fixes the approach, U_r = 12 px
# (5.9 mm at 0.30 m on the D435). Acceleration and jerk limits stay those of the robot configs
# (0.5 m/s², 10 m/s³: the ramps take 0.06 s). t_phi needs no change (w_max 0.5 rad/s, U_phi 10°).
#
# The LR Mate + acA2040 figures are slower (Table II: t_r 4.73-6.55 s, t_phi 3.17-3.87 s)
# because, as the paper says, its velocity limits were lowered for the 30 fps camera: with
# 33 ms between frames (and 8 ms controller ticks) the loop must react more gently. Here:
# v_max 0.025 m/s, a vicinity of U_r = 210 px (24 mm at 0.40 m: the approach rate falls to
# 1 /s from the UR5e's 5 /s) and w_max 0.1 rad/s (the rotation rate w_max / U_phi falls to
# 0.57 /s from 2.9 /s). With the oracle detector these give t_r 5.0 s small / 6.4 s large and
# t_phi 3.2 / 4.2 s, the paper's 5.0 / 6.4 and 3.5 / 3.6 s.
#
# The vicinities are fixed here (U_phi 10 deg for both systems), not the library's `auto`, and the
# rest band is off (the paper has none), so that the paper's method and times still reproduce.
#
# Every value is an override by dotted key (the same as `--set KEY=VALUE`); `--set` on the
# bench command line is applied after these.

tasks: [dsub, horse]
scenes: [normal, clutter]
initial: [small, large]
runs_per_set: 11
detector: cnn
planners: [joint, cartesian]   # the default of bench paper; add ibvs with --planners joint,cartesian,ibvs
seed: 0

systems:
  ur5e_d435:
    label: UR5e + D435
    paper_label: UR5e
    robot: ur5e
    camera: d435
    set:
      robot.cartesian.v_max: 0.03
      servo.U_r: 12.0
      servo.U_phi: 0.1745
      servo.rest_px: 0.0
      servo.rest_rad: 0.0
  lrmate_aca2040:
    label: LR Mate 200iD/7L + acA2040-35gc
    paper_label: LR Mate 200iD/7L
    robot: lrmate200id7l
    camera: aca2040
    set:
      robot.cartesian.v_max: 0.025
      robot.cartesian.w_max: 0.1
      servo.U_r: 210.0
      servo.U_phi: 0.1745
      servo.rest_px: 0.0
      servo.rest_rad: 0.0
