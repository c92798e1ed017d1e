"""`--planner ibvs` (UR5e + D435, dsub, oracle without noise or latency) against ViSP 3.5 on the same 22 runs.

The reference is the peer program ``ibvs_grid.cpp`` (vpServo eye-in-hand, 4 corner points of the
41 × 17 mm box at 0.25 m, CURRENT interaction matrix, adaptive gain 4 / 0.4 / 30, the camera's x,
y, yaw, vpSimulatorCamera at 60 Hz, saturation 0.05 m/s and 0.5 rad/s): its per-run t_r and mean
t_φ are the figures of its README (:data:`VISP_T_R`, :data:`VISP_MEAN_T_PHI`). Per-run t_φ are not
published; they come from :func:`visp_model`, a numpy transcription of that program's loop
(which reproduces every published t_r to the printed 0.01 s and both mean t_φ).

Geometry. ViSP's run i displaces the *camera* by ``t = R (cos θ_i, sin θ_i)`` in the desired
camera frame, ``θ_i = 2π i / 11``, then turns it by ``Δφ_i`` about its own optical axis
(``cdMc = [Rz(Δφ) | t]``). Seen from that camera, the object is at ``−Rz(−Δφ) t`` and turned by
``−Δφ``: that is our initial error ``DX_MM,DY_MM,DPHI_DEG`` (:func:`visp_initial`), with the
target pixel at the principal point (ViSP's desired features are centred on the optical axis).

Prints per run: ViSP's t_r, ours, their ratio, and the same for t_φ, then the means.
Usage: python benchmarks/ibvs_vs_visp.py [--duration 4] [--jobs 2]
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pinocchio as pin

from ravs_joint.sim.run import resolve_config, run_servo

#: ViSP's t_r (s) per run i = 0..10, from the peer program's README.
VISP_T_R = {"small": (1.83, 1.65, 1.47, 1.37, 1.23, 1.28, 1.32, 1.32, 1.47, 1.65, 1.83),
            "large": (2.70, 2.35, 2.07, 2.03, 1.73, 1.97, 1.98, 1.80, 2.10, 2.35, 2.70)}
#: ViSP's mean t_φ (s) per set, from the same README.
VISP_MEAN_T_PHI = {"small": 0.82, "large": 1.39}
#: ViSP's sets: radius R (m), first rotation (deg), step (deg); run i turns by first + i·step.
VISP_SETS = {"small": (0.035, -15.0, 3.0), "large": (0.070, -25.0, 5.0)}
#: The D435 intrinsics of the program (px), its box (m), depth (m), limits, gain and rate.
FX, FY, U0, V0 = 612.405, 610.649, 314.251, 237.778
BOX, DEPTH = (0.041, 0.017), 0.25
V_MAX, W_MAX, GAIN, RATE = 0.05, 0.5, (4.0, 0.4, 30.0), 60.0
#: Overrides of our run: no noise, no latency, no lag, the target pixel on the optical axis.
OVERRIDES = ("detector.oracle.noise_px=0", "detector.oracle.noise_angle=0", "detector.latency=0",
             "sim.lag_tau=0", "sim.dead_ticks=0", f"task.target_px=[{U0}, {V0}]")


def visp_run(name: str, i: int) -> tuple[float, float]:
    """ViSP's run ``i`` of set ``name``: the camera's displacement R (m) at θ_i (rad) and its turn Δφ_i (rad)."""
    radius, first, step = VISP_SETS[name]
    return radius, 2.0 * np.pi * i / 11, float(np.deg2rad(first + step * i))


def visp_initial(name: str, i: int) -> str:
    """Our ``--initial DX_MM,DY_MM,DPHI_DEG`` for ViSP's run ``i`` of set ``name``: the object at
    ``−Rz(−Δφ) t`` (mm) in the camera frame, turned by ``−Δφ`` (deg)."""
    radius, theta, dphi = visp_run(name, i)
    dx, dy = -1e3 * radius * np.cos(theta - dphi), -1e3 * radius * np.sin(theta - dphi)
    return ",".join(repr(float(v) + 0.0) for v in (dx, dy, -np.rad2deg(dphi)))   # + 0.0: no -0.0


def visp_model(radius: float, theta: float, dphi: float, duration: float = 6.0) -> tuple[float, float]:
    """``(t_r, t_φ)`` (s) of ``ibvs_grid.cpp``'s run, transcribed: at ``n / RATE`` the corners are
    projected, t_r (centroid within 1 px of the principal point) and t_φ (yaw within 1°) checked,
    ``e₁ = L⁺ (s − s*)`` with L on v_x, v_y, ω_z at the true depths, ``v = −λ(‖e₁‖∞) e₁``
    (vpAdaptiveGain of the infinity norm), scaled by one factor to ``|v_i| ≤ v_max`` / ``w_max``
    (vpRobot::saturateVelocities) and applied for one period by the exponential map
    (vpSimulatorCamera)."""
    half_l, half_h = 0.5 * BOX[0], 0.5 * BOX[1]
    P = np.array([[-half_l, -half_h, 0.0], [half_l, -half_h, 0.0], [half_l, half_h, 0.0], [-half_l, half_h, 0.0]])
    cdMo = pin.SE3(np.eye(3), np.array([0.0, 0.0, DEPTH]))
    cdMc = pin.SE3(pin.utils.rpyToMatrix(0.0, 0.0, dphi), radius * np.array([np.cos(theta), np.sin(theta), 0.0]))
    oMc = cdMo.inverse() * cdMc
    s_star = (P[:, :2] / DEPTH).reshape(-1)
    lam0, laminf, slope = GAIN
    limits = np.array([V_MAX, V_MAX, W_MAX])
    t_r = t_phi = None
    for n in range(int(duration * RATE)):
        t = n / RATE
        pc = np.array([oMc.actInv(p) for p in P])
        x = pc[:, :2] / pc[:, 2:3]
        if t_r is None and np.hypot(FX * x[:, 0].mean(), FY * x[:, 1].mean()) <= 1.0:
            t_r = t
        if t_phi is None and abs(np.rad2deg(np.arctan2(oMc.rotation[1, 0], oMc.rotation[0, 0]))) <= 1.0:
            t_phi = t
        if t_r is not None and t_phi is not None:
            break
        L = np.vstack([[[-1 / z, 0.0, yi], [0.0, -1 / z, -xi]] for (xi, yi), z in zip(x, pc[:, 2])])  # v_x, v_y, ω_z
        e1 = np.linalg.pinv(L) @ (x.reshape(-1) - s_star)
        v = -((lam0 - laminf) * np.exp(-slope / (lam0 - laminf) * np.max(np.abs(e1))) + laminf) * e1
        v *= float(np.min(limits / np.maximum(np.abs(v), limits)))
        oMc = oMc * pin.exp6(pin.Motion(np.array([v[0], v[1], 0.0]) / RATE, np.array([0.0, 0.0, v[2]]) / RATE))
    return float("nan") if t_r is None else t_r, float("nan") if t_phi is None else t_phi


def ours(job: tuple[str, int, float]) -> tuple[float, float]:
    """``(t_r, t_φ)`` (s) of our ibvs on ViSP's run ``i`` of set ``name``, ``duration`` s long."""
    name, i, duration = job
    cfg = resolve_config(robot="ur5e", camera="d435", task="dsub", planner="ibvs", detector="oracle",
                         initial=visp_initial(name, i), duration=duration, overrides=list(OVERRIDES))
    summary, _ = run_servo(cfg)
    nan = float("nan")
    return (nan if summary["t_r"] is None else summary["t_r"]), (nan if summary["t_phi"] is None else summary["t_phi"])


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--duration", type=float, default=4.0, help="s, length of each of our runs")
    p.add_argument("--jobs", type=int, default=1)
    a = p.parse_args()
    jobs = [(name, i, a.duration) for name in VISP_SETS for i in range(11)]
    with ProcessPoolExecutor(a.jobs) as ex:
        got = dict(zip([(n, i) for n, i, _ in jobs], ex.map(ours, jobs)))
    ratio = lambda x, y: "-" if y == 0 or not np.isfinite(x / y) else f"{x / y:.2f}"
    for name in VISP_SETS:
        print(f"\n{name}: {'run':>3} {'dx mm':>7} {'dy mm':>7} {'dphi':>6} | {'ViSP t_r':>8} {'ours':>6} {'ratio':>5} | "
              f"{'ViSP t_phi*':>11} {'ours':>6} {'ratio':>5} | model t_r")
        model = [visp_model(*visp_run(name, i)) for i in range(11)]
        for i in range(11):
            dx, dy, dp = (float(v) for v in visp_initial(name, i).split(","))
            (tr, tp), (mr, mp), vr = got[(name, i)], model[i], VISP_T_R[name][i]
            print(f"{'':{len(name) + 2}}{i:>3} {dx:>7.2f} {dy:>7.2f} {dp:>6.1f} | "
                  f"{vr:>8.2f} {tr:>6.2f} {ratio(tr, vr):>5} | "
                  f"{mp:>11.2f} {tp:>6.2f} {ratio(tp, mp):>5} | {mr:.2f}")
        tr, tp = np.mean([got[(name, i)][0] for i in range(11)]), np.mean([got[(name, i)][1] for i in range(11)])
        vr, vp = float(np.mean(VISP_T_R[name])), VISP_MEAN_T_PHI[name]
        print(f"{'':{len(name) + 2}}mean{'':>23} | {vr:>8.2f} {tr:>6.2f} {ratio(tr, vr):>5} | "
              f"{vp:>11.2f} {tp:>6.2f} {ratio(tp, vp):>5} | "
              f"{np.mean([m[0] for m in model]):.2f}")
    print("\n* ViSP's per-run t_phi from the transcription of its program (visp_model); the means are its README's.")


if __name__ == "__main__":
    main()
