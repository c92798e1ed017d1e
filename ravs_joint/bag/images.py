"""The camera images of a run, as JPEG: kept while the run goes (:class:`JpegFrames`, the loop's
frame observer) or drawn again from a finished run's commands (:func:`replay_images`).

A replay drives a fresh simulated robot with the commands of ``trajectory.npz``, tick by tick as
the loop did, and grabs every frame the run's camera captured by each tick from the same frame
source (the same renderer, seeded alike, and the run's injected frame faults): the images are
those the detector saw, bit for bit before the JPEG encoding.
"""

from __future__ import annotations

from concurrent.futures import Future, ThreadPoolExecutor
from typing import Iterator

import cv2
import numpy as np

from ..core.loop import TICK_EPS
from ..core.protocols import Frame
from ..errors import ConfigError
from ..perception.obb import OBB
from ..sim.build import Built
from ..sim.frames import SceneFrames
from ..sim.robot import CameraOnRobot, SimulatedRobot

#: JPEG quality (OpenCV's 0-100) of the bag's images.
JPEG_QUALITY = 90

#: How far (rad or m) a replayed joint may drift from trajectory.npz before the replay is refused
#: (the integration is the same; only a trajectory from another run or version differs).
REPLAY_TOLERANCE = 1e-6


def jpeg(image: np.ndarray, quality: int = JPEG_QUALITY) -> bytes:
    """The BGR uint8 image (H×W×3) as JPEG bytes."""
    ok, buf = cv2.imencode(".jpg", image, [cv2.IMWRITE_JPEG_QUALITY, int(quality)])
    if not ok:
        raise RuntimeError("OpenCV could not encode a JPEG")
    return buf.tobytes()


class JpegFrames:
    """The loop's frame observer that keeps every image as JPEG, ``(t_capture, jpeg)`` in
    :meth:`images`.

    The images are encoded on one worker thread (OpenCV releases the GIL while it encodes), beside
    the loop: the loop hands over the frame's array, which nothing changes after its detection.
    """

    def __init__(self, quality: int = JPEG_QUALITY) -> None:
        self.quality = quality
        self._pool = ThreadPoolExecutor(max_workers=1, thread_name_prefix="jpeg")
        self._pending: list[tuple[float, Future]] = []

    def on_frame(self, frame: Frame, obb: OBB | None) -> None:
        if frame.image is not None:
            self._pending.append((float(frame.t_capture), self._pool.submit(jpeg, frame.image, self.quality)))

    def images(self) -> list[tuple[float, bytes]]:
        """Every image so far, encoded (waits for the worker; the worker then ends)."""
        out = [(t, f.result()) for t, f in self._pending]
        self._pool.shutdown(wait=True)
        return out


def replay_images(built: Built, t: np.ndarray, q: np.ndarray, qd_cmd: np.ndarray,
                  quality: int = JPEG_QUALITY) -> Iterator[tuple[float, bytes]]:
    """``(t_capture, jpeg)`` of every frame the run of ``built`` captured over the ticks ``t`` (K,),
    its commands ``qd_cmd`` (K, nv) replayed; ``q`` (K, nv), the run's joint values, checks the replay.

    Raises:
        ConfigError: the replayed joints leave ``q`` (the trajectory is not this run's).
    """
    world = built.world
    if world.renderer is None:
        raise ValueError("replay_images needs a run built with render=True")
    sim = SimulatedRobot(world.robot, world.T_R, world.tracking)
    source = SceneFrames(world.camera, world.scene, CameraOnRobot(sim), world.renderer)
    driver, source = (sim, source) if world.faults is None else world.faults.attach(sim, source)
    for k in range(t.shape[0]):
        state = driver.read_state()
        if abs(state.t - t[k]) > TICK_EPS + 1e-9 or np.max(np.abs(sim.angles - q[k]), initial=0.0) > REPLAY_TOLERANCE:
            raise ConfigError(f"trajectory.npz: tick {k} (t = {t[k]:.3f} s) does not follow from the commands before it "
                              "with run.json's configuration: the files are not of one run")
        while (t_next := source.next_capture()) is not None and t_next <= state.t + TICK_EPS:
            frame = source.grab()
            if frame is None:
                break
            if frame.image is not None:
                yield float(frame.t_capture), jpeg(frame.image, quality)
        driver.send_velocity(qd_cmd[k])
