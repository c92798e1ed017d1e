"""Start poses for the ``near-limit`` and ``near-singular`` faults, derived from the robot's model
and its home configuration (any robot, nothing named).

The scene is placed from the start camera pose (:meth:`~ravs_joint.sim.scene.Scene.place`), so
the object is in view whatever the pose: ``near-limit`` keeps the camera's orientation (the
camera still looks at the table as at home), ``near-singular`` cannot always (a UR-type arm's
wrist singularity turns the camera sideways) and the table turns with it.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..errors import ConfigError
from ..robot import RobotModel

#: How far from its position limit the ``near-limit`` joint starts (rad; 5 % of a shorter range).
NEAR_LIMIT_MARGIN = float(np.deg2rad(3.0))
#: How far from the singular configuration the ``near-singular`` joint starts (rad).
NEAR_SINGULAR_OFFSET = float(np.deg2rad(3.0))
#: A single-joint minimum of σ_min counts as singular below this fraction of σ_min at home.
SINGULAR_FRACTION = 0.02
#: ``near-limit`` keeps σ_min at least this fraction of home's (a limit that is not also a singularity).
REGULAR_FRACTION = 0.5
#: The orientation kept by ``near-limit`` within this angle (rad) of home's.
ORIENTATION_TOL = float(np.deg2rad(0.5))
_SCAN_STEP = float(np.deg2rad(0.5))


def sigma_min(robot: RobotModel, angles: np.ndarray) -> float:
    """The smallest singular value of the camera Jacobian (6, nv) at joint ``angles`` (nv,)."""
    return float(np.linalg.svd(robot.camera_jacobian(robot.q_from_angles(angles)), compute_uv=False)[-1])


def _margin(lo: float, hi: float) -> float:
    return min(NEAR_LIMIT_MARGIN, 0.05 * (hi - lo))


def _keep_orientation(robot: RobotModel, angles: np.ndarray, fixed: int, R_goal: np.ndarray, lo: np.ndarray,
                      hi: np.ndarray, iterations: int = 100) -> np.ndarray | None:
    """``angles`` with every joint but ``fixed`` moved (Gauss-Newton, least change) until the camera's
    rotation is ``R_goal``; None when it cannot within ``ORIENTATION_TOL`` inside ``[lo, hi]``."""
    a = angles.copy()
    free = np.array([i for i in range(robot.nv) if i != fixed])
    for _ in range(iterations):
        pose, J = robot.camera_pose_and_jacobian(robot.q_from_angles(a))
        err = pin.log3(R_goal.T @ pose.rotation)       # the camera's rotation from the goal's, in its own frame
        if np.linalg.norm(err) < 1e-9:
            break
        step = -np.linalg.lstsq(J[3:, free], err, rcond=None)[0]
        a[free] = np.clip(a[free] + np.clip(step, -0.2, 0.2), lo[free], hi[free])
    R = robot.camera_pose(robot.q_from_angles(a)).rotation
    return a if np.linalg.norm(pin.log3(R_goal.T @ R)) <= ORIENTATION_TOL else None


def near_limit_home(robot: RobotModel) -> np.ndarray:
    """Joint angles (nv,) with one joint ``NEAR_LIMIT_MARGIN`` from a position limit, the camera's
    orientation as at home.

    The joint limits are tried nearest to home first; the first whose joint can be moved there
    while the other joints (inside their limits by the margin) restore the camera's orientation,
    and where the camera Jacobian's σ_min stays at least ``REGULAR_FRACTION`` of home's (near a
    limit, not also near a singularity), is taken.

    Raises:
        ConfigError: the robot has no position limit, or none can be reached that way.
    """
    lim, home = robot.limits, robot.home_angles
    R_home = robot.camera_pose(robot.home_q).rotation
    s_home = sigma_min(robot, home)
    margins = np.array([_margin(lo, hi) if np.isfinite(hi - lo) else 0.0 for lo, hi in zip(lim.lower, lim.upper)])
    lo, hi = lim.lower + margins, lim.upper - margins
    sides = [(home[i] - lim.lower[i], i, lo[i]) for i in range(robot.nv) if not lim.continuous[i]]
    sides += [(lim.upper[i] - home[i], i, hi[i]) for i in range(robot.nv) if not lim.continuous[i]]
    for _, i, value in sorted(sides):
        start = home.copy()
        start[i] = value
        kept = _keep_orientation(robot, start, i, R_home, np.minimum(lo, start), np.maximum(hi, start))
        if kept is not None and sigma_min(robot, kept) >= REGULAR_FRACTION * s_home:
            return kept
    raise ConfigError(f"--fault near-limit: no joint of {robot.name} can start {np.rad2deg(NEAR_LIMIT_MARGIN):.0f} deg "
                      "from its limit with the camera turned as at home, away from a singularity")


def near_singular_home(robot: RobotModel) -> np.ndarray:
    """Joint angles (nv,) ``NEAR_SINGULAR_OFFSET`` from a singular configuration, one joint moved.

    Each joint is scanned alone over its range (within half a turn of home); the minima of the
    camera Jacobian's σ_min below ``SINGULAR_FRACTION`` of its home value are singular
    configurations; one of the wrist's (the chain's last three joints) is preferred, then the
    nearest home (else the smallest σ_min found); the joint then starts ``NEAR_SINGULAR_OFFSET``
    back toward home. For a UR-type arm this is the wrist singularity (wrist_2 near 0 or ±π); for
    a spherical wrist, the wrist axes aligned.
    """
    lim, home = robot.limits, robot.home_angles
    s_home = sigma_min(robot, home)
    best: tuple[float, float, int, float] | None = None        # (rank, distance, joint, value)
    for i in range(robot.nv):
        a_lo, a_hi = max(lim.lower[i], home[i] - np.pi), min(lim.upper[i], home[i] + np.pi)
        values = np.arange(a_lo, a_hi, _SCAN_STEP)
        trial = np.tile(home, (values.size, 1))
        trial[:, i] = values
        s = np.array([sigma_min(robot, t) for t in trial])
        k = int(np.argmin(np.where(s <= SINGULAR_FRACTION * s_home, np.abs(values - home[i]), np.inf)))
        singular = s[k] <= SINGULAR_FRACTION * s_home
        k = k if singular else int(np.argmin(s))
        rank = (0.0 if i >= robot.nv - 3 else 1.0) if singular else 2.0      # a wrist singularity first
        key = (rank, abs(values[k] - home[i]) if singular else s[k], i, float(values[k]))
        best = key if best is None or key < best else best
    assert best is not None
    _, _, i, value = best
    start = home.copy()
    start[i] = value + NEAR_SINGULAR_OFFSET * np.sign(home[i] - value)
    start[i] = np.clip(start[i], lim.lower[i], lim.upper[i])
    return start
