"""The table scene and the wrist camera in MuJoCo, placed as the kinematic world places them.

:func:`add_scene` adds to a robot's ``MjSpec``:

* **the table**: a flat square mesh of side :data:`~ravs_joint.sim.textures.TABLE_SIDE` with the
  scene's own table texture (the look's gain, tint and gradient baked in,
  :attr:`Renderer.table_image <ravs_joint.sim.render.Renderer.table_image>`), turned by the
  look's ``table_angle``, :data:`TABLE_DROP` below the scene's plane;
* **each object** (the target first, then the clutter's distractors): a flat mesh the size of its
  drawn image at the scene's plane, textured with the drawn object (its light applied) over the
  table beneath it. MuJoCo 4.1's renderer drew a texture's transparent texels black here, so the
  table is composited in rather than left to show through;
* **the wrist camera** with the camera config's intrinsics (``focal_pixel``, ``principal_pixel``,
  ``resolution``), on the body of the camera frame's parent joint at the placement that puts it
  where the :class:`~ravs_joint.robot.RobotModel`'s camera frame is;
* **the light**: MuJoCo's headlight (a ring light on the camera), which leaves the texture's
  colours as they are when the camera looks straight at the table.

The plane the objects lie in is the scene's table plane, so the scene's ground truth
(:meth:`Scene.truth_obb <ravs_joint.sim.scene.Scene.truth_obb>`) is the rendered objects'.
Pixel convention: OpenCV's (pixel centres at integers), as the camera model's: MuJoCo's
principal point is an offset from the image centre ``((W − 1) / 2, (H − 1) / 2)`` with the
opposite sign.
"""

from __future__ import annotations

from typing import Any

import cv2
import numpy as np
import pinocchio as pin

from ...camera import Camera
from ..render import Renderer
from ..scene import Scene

#: How far below the scene's plane the table lies (m): the objects' meshes sit on it.
TABLE_DROP = 2e-4
#: An object texture's resolution relative to the image's at the working distance.
OVERSAMPLE = 2.0
#: The largest texture side (px).
MAX_TEXTURE = 4096
#: OpenCV's camera axes (x right, y down, z forward) in MuJoCo's (x right, y up, looking along −z).
CV_TO_MJ = np.diag([1.0, -1.0, -1.0])


def _quad(spec: Any, name: str, corners: np.ndarray, toward: np.ndarray, image: np.ndarray) -> None:
    """A one-sided textured quad: ``corners`` (4, 3) world points of the image's corners
    (top-left, top-right, bottom-right, bottom-left), facing ``toward`` (3,); ``image`` BGR uint8."""
    import mujoco
    rgb = np.ascontiguousarray(image[::-1, :, ::-1])        # MuJoCo's rows run bottom-up, RGB
    h, w = rgb.shape[:2]
    tex = spec.add_texture(name=name, type=mujoco.mjtTexture.mjTEXTURE_2D, width=w, height=h, nchannel=3)
    tex.data = rgb.tobytes()
    mat = spec.add_material(name=name, specular=0.0, shininess=0.0, reflectance=0.0)
    mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = name
    uv = [0.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0]
    faces = [0, 1, 2, 0, 2, 3]
    if np.cross(corners[1] - corners[0], corners[2] - corners[0]) @ toward < 0:
        faces = [0, 2, 1, 0, 3, 2]
    mesh = spec.add_mesh(name=name, inertia=mujoco.mjtMeshInertia.mjMESH_INERTIA_SHELL)
    mesh.uservert = corners.reshape(-1).tolist()
    mesh.usertexcoord = uv
    mesh.userface = faces
    mesh.userfacetexcoord = faces
    spec.worldbody.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_MESH, meshname=name, material=name,
                            contype=0, conaffinity=0, group=0)


def _object_texture(renderer: Renderer, k: int, ppm_wanted: float) -> tuple[np.ndarray, np.ndarray]:
    """Object ``k``'s texture (BGR uint8) and its corners (4, 2) in the table frame (m): the drawn
    object at the coarsest level at least ``ppm_wanted`` px/m fine, over the table beneath it."""
    spr, xy, yaw, light = renderer.placed[k]
    k_lv = spr.level_index(ppm_wanted)
    while k_lv + 1 < len(spr.levels) and max(spr.levels[k_lv].bgra.shape[:2]) > MAX_TEXTURE:
        k_lv += 1
    lvl = spr.levels[k_lv]
    h, w = lvl.bgra.shape[:2]
    c, s = np.cos(yaw), np.sin(yaw)
    ta = renderer.look.table_angle
    # sprite px -> table-frame m: xy + R(yaw) ((j, i) - c) / ppm; table-frame m -> texture px
    A = np.array([[c, -s], [s, c]]) / lvl.ppm
    t0 = np.asarray(xy) - A @ np.asarray(lvl.c)
    ca, sa = np.cos(ta), np.sin(ta)
    T = np.array([[ca, sa], [-sa, ca]]) * renderer.table_ppm            # rows: the turned texture axes
    ct = (renderer.texture_px - 1) / 2
    M = np.hstack([T @ A, (T @ t0 + ct)[:, None]])
    table = cv2.warpAffine(renderer.table_image, M, (w, h), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
                           borderMode=cv2.BORDER_REPLICATE).astype(np.float32)
    lit = lvl.bgra[..., :3] * (light * 255.0).astype(np.float32)
    out = table * (1.0 - lvl.bgra[..., 3:]) + lit
    px = np.array([[-0.5, -0.5], [w - 0.5, -0.5], [w - 0.5, h - 0.5], [-0.5, h - 0.5]])
    return np.clip(out + 0.5, 0, 255).astype(np.uint8), px @ A.T + t0


def add_scene(spec: Any, scene: Scene, renderer: Renderer, camera: Camera, working_distance: float) -> None:
    """The table and the objects of ``renderer`` (its scene, look and items) in ``spec``'s world,
    and the headlight."""
    origin, ax = scene.origin, scene.axes
    n = ax[:, 2]
    world = lambda p: origin + p[..., :1] * ax[:, 0] + p[..., 1:2] * ax[:, 1]    # noqa: E731 table frame -> base
    ta = renderer.look.table_angle
    R = np.array([[np.cos(ta), -np.sin(ta)], [np.sin(ta), np.cos(ta)]])
    side = renderer.texture_px / renderer.table_ppm
    sq = np.array([[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]]) * side
    _quad(spec, "table", world(sq @ R.T) + TABLE_DROP * n, -n, renderer.table_image)
    ppm = OVERSAMPLE * 0.5 * (camera.fx + camera.fy) / working_distance
    for k in range(len(renderer.placed)):
        image, corners = _object_texture(renderer, k, ppm)
        _quad(spec, "target" if k == 0 else f"object_{k}", world(corners), -n, image)
    head = spec.visual.headlight
    head.ambient, head.diffuse, head.specular = [0.4] * 3, [0.6] * 3, [0.0] * 3
    spec.visual.global_.offwidth = max(int(spec.visual.global_.offwidth), camera.width)
    spec.visual.global_.offheight = max(int(spec.visual.global_.offheight), camera.height)


def add_camera(spec: Any, camera: Camera, body: str, in_body: pin.SE3) -> None:
    """The wrist camera ``camera`` on MuJoCo body ``body`` at ``in_body`` (its OpenCV optical
    frame in the body's frame)."""
    R = in_body.rotation @ CV_TO_MJ
    quat = np.zeros(4)
    import mujoco
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(R).reshape(-1))
    target = spec.worldbody if body == "world" else spec.body(body)
    cam = target.add_camera(name="wrist", pos=in_body.translation.tolist(), quat=quat.tolist())
    W, H = camera.width, camera.height
    cam.resolution = [W, H]
    cam.sensor_size = [W * 1e-5, H * 1e-5]                  # any pitch: the pixels are what count
    cam.focal_pixel = [camera.fx, camera.fy]
    cam.principal_pixel = [(W - 1) / 2 - camera.cx, (H - 1) / 2 - camera.cy]
