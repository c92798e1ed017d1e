# Defaults of every run. Any value can be overridden with --set KEY=VALUE, by the dotted key
# under which run.json prints it (e.g. --set servo.U_r=40 --set detector.latency=0.02).
# A camera config, then a robot config, may carry a `servo:` section merged over this one
# (a fixed U_r is in pixels, so it follows the camera's resolution; auto computes it in the camera's own).

servo:                  # the paper's pipeline (it gives no values; these are ours)
  U_r: auto             # px, vicinity of the direction, eq. (2); auto: the smallest the loop's delay and the
                        # Cartesian limits allow without overshoot (run.json gives the value chosen)
  U_phi: auto           # rad, vicinity of the orientation, eq. (3); auto: likewise from w_max, alpha_max, zeta_max
  aligned_tol_px: 0.0   # px, "0 if aligned" tolerance of eq. (2)
  aligned_tol_rad: 0.0  # rad, "0 if aligned" tolerance of eq. (3)
  N: 5                  # moving-average size, eq. (4)-(5)
  rest_px: 0.3          # px: rest once the filtered direction is within this (and rest_rad); leave it when the mean of the
                        # raw errors at rest is outside by two standard errors; 0 = off (the paper has no rest)
  rest_rad: 0.001       # rad (0.06 deg): the orientation's band. The rest keeps the joint planner from re-planning on
                        # every noisy detection at the goal (its jerk at the limit, a 30-60 Hz vibration)

planner:
  name: joint           # joint | cartesian | ibvs | joint-position
  diffik:
    epsilon: 0.02       # sigma_min of the camera Jacobian below which damping and slow-down start
    lambda_max: 0.02    # damping at sigma_min = 0
    hold_gain_height: 2.0   # 1/s, camera height along the table normal held
    hold_gain_tilt: 2.0     # 1/s, optical axis held perpendicular to the table
    null_speed: 0.05    # rad/s, null-space motion away from joint limits at a limit (redundant arms, joint planner)
    weights: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]   # twist rows v_x v_y v_z w_x w_y w_z in the least squares
  guard:
    position_margin: 0.02   # rad, kept from every position limit
    extra_ticks: 2          # ticks past ceil(T_D/T_R) for which stopping must stay possible
  ibvs:                 # classical IBVS baseline on the OBB corners: ViSP's adaptive gain
                        # lambda(x) = (lambda_0 - lambda_inf) exp(-slope_0 x / (lambda_0 - lambda_inf)) + lambda_inf
                        # of x = |L^+ e|_inf (velocity-space error: m for v_x, v_y, rad for w_z), as vpServo
    lambda_0: 4.0       # 1/s, gain at x = 0
    lambda_inf: 0.4     # 1/s, gain for a large error (0 < lambda_inf <= lambda_0)
    slope_0: 30.0       # 1/s per m or rad of x, minus the slope of lambda at x = 0
  position:             # joint-position planner: goal pose per detection, Ruckig position interface
    goal_window: 300    # last detections whose goals (base frame, latency compensated) are averaged
    replan_mm: 0.02     # mm: a goal that moved less than this from the one followed is not re-planned
    replan_deg: 0.01    # deg: likewise for its turn
    defer_mm: 0.5       # mm: a smaller goal change while the arm still moves waits for it to arrive (then from rest)
    defer_deg: 0.2      # deg: likewise for its turn
    ik_iterations: 10   # Newton steps of the inverse kinematics at most
    ik_tolerance: 1.0e-8   # m, rad: pose error at which the inverse kinematics stops
    moved_mm: 2.0       # mm: a goal farther than this (and six spreads) from the window's mean does not join it...
    moved_deg: 1.0      # deg: ...nor one whose turn is farther than this
    moved_after: 3      # such goals in a row, agreeing with each other: the target moved, the window starts again from them

scene:
  name: normal          # normal | clutter (set by --scene)
  distractors: 5        # objects beside the target in the clutter scene (the first ones look-alikes)
  exposure: 0.004       # s, exposure for motion blur when the camera config gives none

detector:
  kind: oracle          # oracle | classical | cnn | yolo (set by --detector)
  latency: 0.008        # s, capture to detection landing, fixed per run (run.json also gives the measured time)
  weights: null         # cnn weights file (null = the weights shipped for the task); yolo: its model file, .pt or .onnx (required)
  classical:            # also any ClassicalParams field: aspect (the task's by default), aspect_tol, min_contrast, min_area, max_area, gate, shadow_dev, band
    shape: null         # outline for the perspective fit: a .npz file, false for none, null = the one shipped for the task
    fit_iters: 4        # Gauss-Newton steps of the perspective fit
    fit_rms: 1.5        # px, edge residual RMS above which the fit is not trusted (the silhouette box is kept)
  cnn:
    threads: 1          # torch threads of the detector
    track: true         # start each frame from the previous detection (the locator runs when it is lost)
    passes: 2           # refiner passes
    tolerance: null     # px: a first frame stops refining once the next pass would move the centre less (0: always all passes); null = as the weights recommend (trained by train: 0), else 0.75
    track_tolerance: null  # px: the same for a tracked frame (at rest one pass; not with tta); null = as the weights recommend (train: 0), else 0.05
    presence: null      # refiner presence below which a candidate is refused; null = as the weights recommend (learned by train), else 0.5
    tta: null           # also read the crop turned by pi in the last pass; null = as the weights recommend (horse: true)
    coarse: auto        # precision of the locator and all refiner passes but the last: auto (bfloat16 if the CPU has it natively), bfloat16, float32
  yolo:                 # an Ultralytics OBB model (pip install ravs-joint[yolo]); class 0 is the target
    threads: 1          # torch (.pt) or onnxruntime (.onnx) threads of the detector
    conf: 0.25          # lowest class-0 score of a candidate
    iou: 0.7            # probabilistic IoU above which the rotated NMS drops the lower-scored box
    imgsz: null         # px, square network input; null = the model's own (ONNX input, training size, else 640)
    track: true         # choose among the candidates by consistency with the previous detection
    gate: 1.0           # scale of that consistency weight, in previous long sides
    tta: false          # also run the image mirrored left-right and average the two boxes (twice the time)
    refine: null        # cnn weights file or task name (dsub): its refiner polishes YOLO's chosen box, the precision is then the
                        # refiner's (YOLO detects and chooses); tracked frames refine the previous box, YOLO runs when presence drops
  oracle:
    noise_px: 0.3       # px, centre noise sigma per axis
    noise_angle: 0.0034906585   # rad (0.2 deg), angle noise sigma
    dropout: 0.0        # probability of a frame without detection
  gate:                 # every detection is tested before the filter; a rejected one counts as missing (DETECTION_REJECTED)
    timeout: 0.25       # s without an accepted detection: the arm brakes to rest within its limits (DETECTION_TIMEOUT)
                        # and the track is stale (the next box is taken where two boxes in a row agree)
    lost_after: 2.0     # s without an accepted detection: the target is lost for good (TARGET_LOST), the arm at rest
    size_ratio: 2.0     # long side within this factor of the object's at the working distance (task object_size, camera fx, fy)
    track_size_ratio: 1.5   # ...and within this factor of the median long side of the recent track
    aspect_ratio: 1.5   # long/short side within this factor of the task's object_size ratio
    jump_margin_px: 20.0    # px: the centre may move at most this beyond what the camera at v_max, w_max moves it since the last accepted box
    track_window: 10    # accepted boxes whose median long side is the track's size

sim:
  duration: 20.0        # s, length of a run (paper: 20 s)
  T_R: null             # s, controller period; null = the robot's
  lag_tau: 0.0          # s, first-order velocity tracking lag of the robot (0 = ideal)
  dead_ticks: 0         # ticks of pure delay before a command takes effect

run:
  seed: 0
  converged_mm: 0.5     # mm: converged = position error within this over the last settle_window seconds...
  converged_deg: 0.5    # deg: ...and orientation error within this
  settle_window: 1.0    # s

robot_defaults:         # used for a robot given by --urdf that does not say
  T_R: 0.002
  cartesian: {v_max: 0.05, a_max: 0.5, j_max: 10.0, w_max: 0.5, alpha_max: 3.0, zeta_max: 30.0}
