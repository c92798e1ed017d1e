"""Robots given only by URDF files (no packaged configuration), as the command line's ``--urdf``
options describe them.

Such a robot is three files in one folder, named after a common stem: ``{stem}.urdf`` (the
kinematic chain), ``{stem}_limits.yaml`` (joint limits) and ``{stem}.txt``, whitespace-separated
``key=value`` tokens giving ``home_q`` (rad, comma-separated, one per joint) and
``camera_mount`` (the camera's optical frame in the end-effector frame: x, y, z in m, then roll,
pitch, yaw in rad, comma-separated).
"""

from __future__ import annotations

from pathlib import Path


def urdf_robot_args(folder: str | Path, stem: str, ee_frame: str = "flange") -> dict[str, str]:
    """The ``--urdf`` style arguments of the robot ``stem`` in ``folder`` (see the module).

    Returns:
        ``urdf``, ``ee_frame``, ``home_q``, ``camera_mount``, ``limits`` as strings: keyword
        arguments of ``resolve_config`` in :mod:`ravs_joint.sim` (the ``--urdf``, ``--ee-frame``,
        ``--home-q``, ``--camera-mount`` and ``--limits`` options).

    Raises:
        OSError: a file is missing; KeyError: ``{stem}.txt`` lacks ``home_q`` or ``camera_mount``.
    """
    folder = Path(folder)
    spec = dict(token.split("=", 1) for token in (folder / f"{stem}.txt").read_text().split())
    return {"urdf": str(folder / f"{stem}.urdf"), "ee_frame": ee_frame, "home_q": spec["home_q"],
            "camera_mount": spec["camera_mount"], "limits": str(folder / f"{stem}_limits.yaml")}
