"""The MuJoCo world (``--world mujoco``): the robot's own model under MuJoCo's physics and its
rendered wrist camera, in the scene the kinematic world draws.

* :mod:`.model`: the URDF or MJCF into an ``MjSpec``, velocity actuators, gravity compensation,
  torque limits (:class:`~.model.Physics`, section ``sim.mujoco``);
* :mod:`.scene`: the table, the objects and the camera;
* :mod:`.world`: compiled once per run, checked against the robot model's kinematics;
* :mod:`.driver`: the robot driver (commands in, MuJoCo's joint states back);
* :mod:`.frames`: the frame source (MuJoCo's offscreen rendering);
* :mod:`.realtime`: ``ravs-joint run --driver mujoco``.

Importing this package does not import MuJoCo; :func:`~.world.build_world` does. It sets
``MUJOCO_GL=egl`` unless the environment says otherwise: MuJoCo chooses its OpenGL backend
when it is first imported, and without a display only EGL or OSMesa render offscreen.
"""

import os

os.environ.setdefault("MUJOCO_GL", "egl")
