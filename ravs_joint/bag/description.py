"""The robot description a bag carries: the URDF's text, with a simple visual added to each link
that has none, so that Foxglove and RViz 2 draw an arm from ``/robot_description`` and ``/tf``.

The packaged URDFs built from published kinematics (``ur5e``, ``lrmate200id7l``) carry no
geometry: each link without a ``<visual>`` gets a grey cylinder from its origin to each child
joint's origin (and a sphere at its origin). Links with visuals are left as they are (their
``package://`` meshes resolve where the viewer finds the package). Kinematics, names and limits
are not touched: the text is the URDF the run loaded, plus ``<visual>`` elements.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pinocchio as pin

#: The drawn links' radius (m) and colour (RGBA).
LINK_RADIUS = 0.03
LINK_RGBA = "0.75 0.75 0.78 1"


def _origin_xyz(joint: ET.Element) -> np.ndarray:
    o = joint.find("origin")
    return np.zeros(3) if o is None else np.array([float(x) for x in o.get("xyz", "0 0 0").split()])


def _visual(link: ET.Element, geometry: ET.Element, xyz: np.ndarray, rpy: np.ndarray) -> None:
    v = ET.SubElement(link, "visual")
    ET.SubElement(v, "origin", xyz=" ".join(f"{x:.9g}" for x in xyz), rpy=" ".join(f"{x:.9g}" for x in rpy))
    g = ET.SubElement(v, "geometry")
    g.append(geometry)
    m = ET.SubElement(v, "material", name="ravs_joint_link")
    ET.SubElement(m, "color", rgba=LINK_RGBA)


def with_link_visuals(urdf_text: str, radius: float = LINK_RADIUS) -> str:
    """``urdf_text`` with a cylinder along every link without a visual (see the module)."""
    root = ET.fromstring(urdf_text)
    links = {link.get("name"): link for link in root.findall("link")}
    bare = {name for name, link in links.items() if link.find("visual") is None}
    if not bare:
        return urdf_text
    for name in bare:
        _visual(links[name], ET.Element("sphere", radius=f"{radius:.9g}"), np.zeros(3), np.zeros(3))
    for joint in root.findall("joint"):
        parent = joint.find("parent")
        if parent is None or parent.get("link") not in bare:
            continue
        p = _origin_xyz(joint)
        length = float(np.linalg.norm(p))
        if length < 1e-6:
            continue
        R = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), p / length).matrix()
        _visual(links[parent.get("link")], ET.Element("cylinder", radius=f"{radius:.9g}", length=f"{length:.9g}"),
                p / 2, pin.rpy.matrixToRpy(R))
    return ET.tostring(root, encoding="unicode")


def robot_description(urdf_path: str | Path) -> str | None:
    """The description of the robot loaded from ``urdf_path``: its URDF with link visuals added;
    None for an MJCF model (no URDF to give)."""
    text = Path(urdf_path).read_text(encoding="utf-8", errors="replace")
    try:
        root = ET.fromstring(text)
    except ET.ParseError:
        return None
    return with_link_visuals(text) if root.tag == "robot" else None
