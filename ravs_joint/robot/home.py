"""A camera-down home configuration found by inverse kinematics (``ravs-joint add-robot``).

The home is a configuration where the camera's optical axis (camera +z) points straight down
(−z of the base frame), the camera is ``working_distance`` above a table point in front of the
robot (+x of the base), every bounded joint is at least a margin from its limits, the camera
Jacobian is well conditioned, and the initial-error region around it (±70 mm in the camera's x
and y, ±25° about its optical axis) is reachable with the same margin, checked by inverse
kinematics at the region's eight corners. Several table points and seeds are tried, all fixed
(the search is deterministic), and the best-conditioned home that passes every check is kept.

Configurations are Pinocchio ``q`` (nq,), motions and joint angles (nv,); lengths in m, angles
in rad. Every function but :func:`search_home` is a small pure function of its arguments (the
robot's ``pin.Data`` is its kinematics cache: pass ``robot.with_own_data()`` to keep yours).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from itertools import product

import numpy as np
import pinocchio as pin

from ..errors import RobotModelError
from .mjcf import home_keyframe, is_mjcf
from .model import RobotModel

DOWN = np.array([0.0, 0.0, -1.0])


@dataclass(frozen=True)
class HomeSearch:
    """What a home must satisfy and how hard to look for it.

    Attributes:
        working_distance: camera to table along the optical axis at home, m.
        margin: least clearance of every bounded joint from its limits, rad (m for a prismatic
            joint); capped at ``margin_share`` of the joint's range.
        margin_share: the cap, a fraction of a joint's range.
        region_xy: half-width of the initial-error region in the camera's x and y, m.
        region_yaw: half-width of the region about the optical axis, rad.
        radii: table points' distances from the base axis, fractions of the arm's length.
        heights: camera heights above the base origin, fractions of the arm's length (the
            working distance itself, i.e. a table at the base's height, is always tried first).
        n_seeds: random seeds per table point (besides the neutral and the mid-range configurations).
        seed: of the random generator of the seeds.
        tol_position: IK tolerance on the position, m. tol_angle: on the axis, rad.
        iterations: damped-Newton iterations per solve.
    """

    working_distance: float
    margin: float = 0.3
    margin_share: float = 0.15
    region_xy: float = 0.07
    region_yaw: float = float(np.radians(25.0))
    radii: tuple[float, ...] = (0.4, 0.5, 0.3, 0.6)
    heights: tuple[float, ...] = (0.3, 0.15, 0.45)
    n_seeds: int = 6
    seed: int = 0
    tol_position: float = 1e-5
    tol_angle: float = 1e-5
    iterations: int = 150


@dataclass(frozen=True)
class HomeResult:
    """The home found by :func:`search_home`.

    Attributes:
        angles: joint values (nv,), rad (m for prismatic joints), what ``home_q`` holds.
        camera: camera pose in the base frame (translation m).
        table_point: the table point (3,) below the camera, m.
        tilt_deg: angle of the optical axis from straight down, degrees.
        condition: condition number of the 6 x nv LOCAL camera Jacobian.
        sigma_min: its smallest singular value.
        clearance: least joint clearance from a limit at home, rad (inf if every joint is continuous).
        corners: how many of the region's 8 corners were reached (all of them, or no result).
        tried: candidate homes solved; seconds: time the search took.
        rejected: reason -> how many candidates it rejected.
    """

    angles: np.ndarray
    camera: pin.SE3
    table_point: np.ndarray
    tilt_deg: float
    condition: float
    sigma_min: float
    clearance: float
    corners: int
    tried: int
    seconds: float
    rejected: dict[str, int] = field(default_factory=dict)


def joint_margins(robot: RobotModel, spec: HomeSearch) -> tuple[np.ndarray, np.ndarray]:
    """The allowed range (lower, upper), each (nv,), of every joint with its margin taken off."""
    lim = robot.limits
    span = np.where(lim.continuous, 0.0, lim.upper - lim.lower)
    m = np.minimum(spec.margin, spec.margin_share * span)
    return lim.lower + m, lim.upper - m


def _clamp(robot: RobotModel, q: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    return robot.q_from_angles(np.clip(robot.angles_from_q(q), lo, hi))


def axis_error(z: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """The rotation vector (3,), rad, that turns the unit axis ``z`` (3,) onto ``goal`` (3,) the
    shortest way (angle times the unit normal; a horizontal normal when they are opposite)."""
    c = float(np.clip(z @ goal, -1.0, 1.0))
    n = np.cross(z, goal)
    s = np.linalg.norm(n)
    if s < 1e-9:
        if c > 0:
            return np.zeros(3)
        n, s = np.cross(z, np.eye(3)[int(np.argmin(np.abs(z)))]), 1.0
        s = np.linalg.norm(n)
    return np.arccos(c) * n / s


def _dls(J: np.ndarray, e: np.ndarray, damping: float = 1e-6) -> np.ndarray:
    """Damped least-squares step (nv,) for the task Jacobian ``J`` (k, nv) and error ``e`` (k,)."""
    return J.T @ np.linalg.solve(J @ J.T + damping * np.eye(J.shape[0]), e)


def solve_down(robot: RobotModel, q0: np.ndarray, point: np.ndarray, lo: np.ndarray, hi: np.ndarray,
               spec: HomeSearch) -> tuple[np.ndarray, bool]:
    """Damped-Newton IK from ``q0`` (nq,): the camera at ``point`` (3,), m, base frame, its optical
    axis straight down, any turn about it; joints kept in [lo, hi] (nv,), a secondary pull toward
    the middle of those ranges in the null space. Returns (q (nq,), converged)."""
    bounded = np.isfinite(lo) & np.isfinite(hi)
    mid = np.where(bounded, 0.5 * (np.where(bounded, lo, 0.0) + np.where(bounded, hi, 0.0)), 0.0)
    half = np.where(bounded, np.maximum(0.5 * (np.where(bounded, hi, 1.0) - np.where(bounded, lo, -1.0)), 1e-3), 1.0)
    q = _clamp(robot, q0, lo, hi)
    for _ in range(spec.iterations):
        pin.computeJointJacobians(robot.model, robot.data, q)
        M = pin.updateFramePlacement(robot.model, robot.data, robot.camera_frame_id)
        Jw = pin.getFrameJacobian(robot.model, robot.data, robot.camera_frame_id, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        z = M.rotation[:, 2]
        e_p, e_r = point - M.translation, axis_error(z, DOWN)
        if np.linalg.norm(e_p) < spec.tol_position and np.linalg.norm(e_r) < spec.tol_angle:
            return q, True
        P = np.eye(3) - np.outer(z, z)
        J = np.vstack([Jw[:3], P @ Jw[3:]])
        dq = _dls(J, np.concatenate([e_p, e_r]))
        pull = np.where(bounded, -(robot.angles_from_q(q) - mid) / half ** 2, 0.0)
        dq += 0.05 * (pull - np.linalg.pinv(J, rcond=1e-6) @ (J @ pull))
        norm = np.linalg.norm(dq)
        q = _clamp(robot, robot.integrate(q, dq * min(1.0, 0.5 / norm) if norm > 0 else dq), lo, hi)
    return q, False


def solve_pose(robot: RobotModel, q0: np.ndarray, target: pin.SE3, lo: np.ndarray, hi: np.ndarray,
               spec: HomeSearch) -> tuple[np.ndarray, bool]:
    """Damped-Newton IK from ``q0`` (nq,) to the camera pose ``target`` (base frame), joints kept in
    [lo, hi] (nv,). Below 6 DoF only the camera's x, y and turn about its axis are asked for (what
    the servo controls). Returns (q (nq,), converged)."""
    rows = [0, 1, 2, 3, 4, 5] if robot.nv >= 6 else [0, 1, 5]
    lin, ang = [r for r in rows if r < 3], [r for r in rows if r >= 3]
    q = q0.copy()
    for _ in range(spec.iterations):
        M, J = robot.camera_pose_and_jacobian(q)
        e = pin.log6(M.actInv(target)).vector      # LOCAL error twist of the camera, [v; w]
        if np.linalg.norm(e[lin]) < 10 * spec.tol_position and np.linalg.norm(e[ang]) < 10 * spec.tol_angle:
            return q, True
        Jl = pin.Jlog6(M.actInv(target)) @ J
        dq = _dls(Jl[rows], e[rows])
        norm = np.linalg.norm(dq)
        q = _clamp(robot, robot.integrate(q, dq * min(1.0, 0.5 / norm) if norm > 0 else dq), lo, hi)
    return q, False


def region_corners(home: pin.SE3, spec: HomeSearch) -> list[pin.SE3]:
    """The 8 corners of the initial-error region around the camera pose ``home``: ±``region_xy``
    in the camera's x and y, ±``region_yaw`` about its optical axis."""
    d, a = spec.region_xy, spec.region_yaw
    return [home * pin.SE3(pin.rpy.rpyToMatrix(0.0, 0.0, sa * a), np.array([sx * d, sy * d, 0.0]))
            for sx, sy, sa in product((-1, 1), repeat=3)]


def conditioning(robot: RobotModel, q: np.ndarray) -> tuple[float, float]:
    """(condition number, smallest singular value) of the 6 x nv LOCAL camera Jacobian at ``q``."""
    sv = np.linalg.svd(robot.camera_jacobian(q), compute_uv=False)
    return (float(sv[0] / sv[-1]) if sv[-1] > 0 else float("inf")), float(sv[-1])


def arm_length(robot: RobotModel) -> float:
    """Sum of the distances between the origins of the joints moving the camera, root first, and
    on to the camera, at neutral, m."""
    m, d = robot.model, robot.model.createData()
    pin.framesForwardKinematics(m, d, pin.neutral(m))
    chain, j = [], m.frames[robot.camera_frame_id].parentJoint
    while j > 0:
        chain.insert(0, j)
        j = m.parents[j]
    pts = [d.oMi[j].translation for j in chain] + [d.oMf[robot.camera_frame_id].translation]
    return float(sum(np.linalg.norm(b - a) for a, b in zip(pts, pts[1:])))


def table_points(robot: RobotModel, spec: HomeSearch) -> list[np.ndarray]:
    """Candidate camera positions (3,) at home, m, base frame: in front (+x) of the first joint's
    origin ``o`` at the fractions ``radii`` of the arm's length, at the working distance above the
    base's height (a table level with the base) first, then at ``heights`` fractions of the arm's
    length above and below ``o``."""
    L = arm_length(robot)
    d = robot.model.createData()
    pin.forwardKinematics(robot.model, d, pin.neutral(robot.model))
    o = d.oMi[1].translation
    zs = [spec.working_distance] + [o[2] + s * h * L for h in spec.heights for s in (1.0, -1.0)]
    return [np.array([o[0] + r * L, o[1], z]) for z in zs for r in spec.radii]


def seeds(robot: RobotModel, spec: HomeSearch) -> list[np.ndarray]:
    """Fixed IK seeds (nq,): an MJCF's ``home`` keyframe first (clipped into the ranges, a joint it
    does not name at 0), then the neutral configuration, the middle of the ranges, ``n_seeds`` random."""
    lim = robot.limits
    lo = np.where(lim.continuous, -np.pi, lim.lower)
    hi = np.where(lim.continuous, np.pi, lim.upper)
    rng = np.random.default_rng(spec.seed)
    key = home_keyframe(robot.urdf_path) if is_mjcf(robot.urdf_path) else None
    out = [] if key is None else [robot.q_from_angles(np.clip([key.get(j, 0.0) for j in robot.joint_names], lo, hi))]
    out += [pin.neutral(robot.model), robot.q_from_angles(np.where(lim.continuous, 0.0, 0.5 * (lo + hi)))]
    return out + [robot.q_from_angles(rng.uniform(lo, hi)) for _ in range(spec.n_seeds)]


def region_reached(robot: RobotModel, q: np.ndarray, spec: HomeSearch, lo: np.ndarray, hi: np.ndarray) -> int:
    """How many corners of the region around the camera pose at ``q`` IK reaches from ``q``, within [lo, hi]."""
    return sum(solve_pose(robot, q, c, lo, hi, spec)[1] for c in region_corners(robot.camera_pose(q), spec))


def search_home(robot: RobotModel, spec: HomeSearch) -> HomeResult:
    """The best-conditioned camera-down home whose region is reachable (see the module).

    Raises:
        RobotModelError: no candidate passes every check; the message says what failed most.
    """
    t0 = time.perf_counter()
    lo, hi = joint_margins(robot, spec)
    found, rejected = [], {"IK did not converge": 0}
    for point, q0 in product(table_points(robot, spec), seeds(robot, spec)):
        q, ok = solve_down(robot, q0, point, lo, hi, spec)
        if not ok:
            rejected["IK did not converge"] += 1
            continue
        found.append((conditioning(robot, q), q, point))
    found.sort(key=lambda c: c[0][0])
    rejected["region not reachable"] = 0
    for (cond, smin), q, point in found:
        if region_reached(robot, q, spec, lo, hi) == 8:
            table = point + spec.working_distance * DOWN
            return _result(robot, q, table, cond, smin, len(found), time.perf_counter() - t0, rejected)
        rejected["region not reachable"] += 1
        if rejected["region not reachable"] >= 12:
            break
    why = ", ".join(f"{k}: {v}" for k, v in rejected.items() if v)
    raise RobotModelError(f"no camera-down home found for {robot.name} at {spec.working_distance} m "
                          f"({why}); check the ee frame (--ee-frame) and the tool axis it gives")


def _result(robot: RobotModel, q: np.ndarray, table: np.ndarray, cond: float, smin: float, tried: int,
            seconds: float, rejected: dict[str, int]) -> HomeResult:
    M = robot.camera_pose(q)
    angles = robot.angles_from_q(q)
    lim = robot.limits
    clear = np.where(lim.continuous, np.inf, np.minimum(angles - lim.lower, lim.upper - angles))
    tilt = float(np.degrees(np.arccos(np.clip(M.rotation[:, 2] @ DOWN, -1.0, 1.0))))
    return HomeResult(angles, M, table, tilt, cond, smin, float(np.min(clear)), 8, tried, seconds, dict(rejected))
