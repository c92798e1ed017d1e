"""The paper's published figures (Tables II, III and IV), to print beside ours.

Values as printed in the paper (§IV): MAE of the final errors Δx, Δy (mm) and Δφ (°), and the
mean times t_r, t_φ (s) to reach 1 px and 1°, per system, initial-error set and scene ("normal",
"clutter"). Table IV compares the UR5e dsub clutter result with two baselines' published numbers
(absolute, and relative to the initial error in % or as a mean speed).
"""

from __future__ import annotations

METRICS = ("dx_mm", "dy_mm", "dphi_deg", "t_r", "t_phi")

#: Paper's system names, keyed like configs/experiments/paper.yaml.
SYSTEM_NAMES = {"ur5e_d435": "UR5e", "lrmate_aca2040": "LR Mate 200iD/7L"}


def _table(ur: dict[str, list[float]], lr: dict[str, list[float]]) -> dict[tuple[str, str, str], dict[str, float]]:
    """Per (system, initial, scene): the five metrics. Columns are small n, small c, large n, large c."""
    cols = [("small", "normal"), ("small", "clutter"), ("large", "normal"), ("large", "clutter")]
    out: dict[tuple[str, str, str], dict[str, float]] = {}
    for system, tab in (("ur5e_d435", ur), ("lrmate_aca2040", lr)):
        for k, (ini, scene) in enumerate(cols):
            out[(system, ini, scene)] = {m: tab[m][k] for m in METRICS}
    return out


#: Table II, task dsub.
TABLE_II = _table(
    {"dx_mm": [0.25, 0.18, 0.15, 0.18], "dy_mm": [0.10, 0.05, 0.21, 0.05], "dphi_deg": [0.10, 0.07, 0.09, 0.07],
     "t_r": [1.36, 1.30, 2.49, 2.49], "t_phi": [0.59, 0.53, 0.93, 0.95]},
    {"dx_mm": [0.25, 0.42, 0.21, 0.40], "dy_mm": [0.08, 0.11, 0.13, 0.09], "dphi_deg": [0.12, 0.67, 0.14, 0.44],
     "t_r": [5.28, 4.73, 6.29, 6.55], "t_phi": [3.17, 3.87, 3.39, 3.77]},
)

#: Table III, task toy horse.
TABLE_III = _table(
    {"dx_mm": [0.98, 1.07, 1.11, 0.81], "dy_mm": [0.92, 0.36, 0.91, 0.29], "dphi_deg": [0.94, 0.43, 0.94, 0.32],
     "t_r": [2.11, 3.41, 3.89, 4.64], "t_phi": [1.27, 1.74, 2.04, 2.48]},
    {"dx_mm": [0.78, 0.81, 0.63, 1.08], "dy_mm": [0.18, 0.34, 0.24, 0.27], "dphi_deg": [0.53, 0.34, 0.49, 0.37],
     "t_r": [8.80, 8.22, 9.91, 10.0], "t_phi": [4.59, 3.64, 4.09, 4.06]},
)

TABLES = {"dsub": TABLE_II, "horse": TABLE_III}

#: Table IV: (absolute, relative) per metric; relative is % of the initial error for Δx, Δy, Δφ,
#: and the mean speed (mm/s, rad/s) for t_r, t_φ. None: not reported.
TABLE_IV = {
    "Ma et al. 2020 (IBVS, point features)": {"dx_mm": (0.02, 0.13), "dy_mm": (0.02, 0.10), "dphi_deg": (None, None),
                                              "t_r": (15.0, 1.64), "t_phi": (None, None)},
    "Yan et al. 2022 (DNN point/line features)": {"dx_mm": (0.17, 2.90), "dy_mm": (0.16, 8.10), "dphi_deg": (0.18, 10.7),
                                                  "t_r": (None, None), "t_phi": (None, None)},
    "paper (UR5e, dsub, small, clutter)": {"dx_mm": (0.18, 0.40), "dy_mm": (0.05, 0.10), "dphi_deg": (0.07, 0.70),
                                           "t_r": (1.30, 53.8), "t_phi": (0.53, 0.33)},
}
