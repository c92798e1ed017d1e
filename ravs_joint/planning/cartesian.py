"""The paper's Cartesian planner (Algorithm 2), the reference the joint planner is compared with.

Per detection: targets ``v_t, v̇_t, v̈_t = v_max r, v̇_max r, v̈_max r`` (and likewise ω) from
eq. (8)–(9); the quintic from the previous targets to these over ``[0, T_D]`` (eq. 10–11);
``K = round(T_D / T_R)`` samples at ``linspace(0, T_D, K)``, one sent per tick (the last one held
if the next detection is late); the start values of the next segment are these targets.
Every tick the camera twist ``(v_x, v_y, ω_z) = −(v, ω)`` (toward the target: an object right
of the image centre moves the camera +x) plus the held DoF is
turned into joint velocities by damped least squares at the current configuration. No joint
limit is enforced: this is the method as published, and its limit ratios are reported as they
come out (max over ticks of the commanded joint velocity's finite differences over the limits).
"""

from __future__ import annotations

import numpy as np

from ..robot import RobotModel
from ..servo import Quintic, map_targets
from ..servo.mapping import CartesianLimits
from .base import DiffIKParams, ReplanInput, ReplanResult
from .diffik import camera_twist_to_joints, singularity_status, stopped_command


class CartesianPlanner:
    """Algorithm 2 on the camera twist (x, y, yaw), mapped to joints every tick.

    Args:
        robot: the servoed robot.
        cartesian: twist limits (all six used, eq. 8–9).
        T_R, T_D: controller and detection periods (s).
        diffik: damping and held-DoF gains (null-space motion is not used).
    """

    name = "cartesian"

    def __init__(self, robot: RobotModel, cartesian: CartesianLimits, T_R: float, T_D: float, diffik: DiffIKParams) -> None:
        self.robot = robot
        self.cartesian = cartesian
        self.diffik = diffik
        self.T_R = float(T_R)
        self.T_D = float(T_D)
        self.K = max(2, int(round(T_D / T_R)))
        self._start = np.zeros((3, 3))     # rows v, v̇, v̈; columns x, y, φ
        self._samples = np.zeros((self.K, 3))
        self._t0 = 0.0
        self._reference = None
        self._stop = False

    def start(self, q: np.ndarray) -> None:
        self._start = np.zeros((3, 3))
        self._samples = np.zeros((self.K, 3))
        self._t0 = 0.0
        self._reference = self.robot.camera_pose(q)
        self._stop = False

    def replan(self, inp: ReplanInput) -> ReplanResult:
        """New segment at ``inp.t`` (s) toward the targets of ``inp.r_nf``, ``inp.phi_nf`` (the raw detection
        unused); ``inp.stop`` (zero targets): once the twist is zero, the held DoF's decaying command ends at zero."""
        self._stop = inp.stop
        c = self.cartesian
        tg = map_targets(inp.r_nf, inp.phi_nf, c)
        target = np.array([[tg.v[0], tg.v[1], tg.w], [tg.v_dot[0], tg.v_dot[1], tg.w_dot],
                           [tg.v_ddot[0], tg.v_ddot[1], tg.w_ddot]])
        quintic = Quintic.from_boundary(self._start, target, self.T_D)
        self._samples = quintic(np.linspace(0.0, self.T_D, self.K))
        self._start = target
        self._t0 = inp.t
        return ReplanResult(*singularity_status(self.robot, inp.q, self.diffik.epsilon))

    def twist(self, t: float) -> np.ndarray:
        """The sample (3,) ``(v_x, v_y, ω)`` of the current segment at tick time ``t`` (direction space)."""
        i = int(round((t - self._t0) / self.T_R))
        return self._samples[min(max(i, 0), self.K - 1)]

    def command(self, t: float, q: np.ndarray) -> np.ndarray:
        s = self.twist(t)
        qd = camera_twist_to_joints(self.robot, self.diffik, self._reference, q, -s[:2], -float(s[2]))
        return stopped_command(qd, self.robot.limits.velocity) if self._stop and not s.any() else qd
