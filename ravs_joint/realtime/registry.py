"""What ``--driver`` and ``--camera-source`` may name, and how each is made.

A choice is ``KIND`` or ``KIND:ARG`` (split at the first colon: a replay path may hold more):
``--driver sim | mujoco | ur:HOST``, ``--camera-source render | replay:PATH | realsense[:SERIAL]
| basler[:SERIAL] | mujoco``. Each kind is an :class:`Entry` of :data:`DRIVERS` or :data:`SOURCES`: whether
it takes an argument, and its factory as ``"module:function"``, imported only when the kind is
chosen. A kind whose module or function is not there, or whose module cannot be imported (its
SDK not installed), is refused in one line, "not available in this build", before anything is
built. So a new driver or camera plugs in by writing its module and, if its name is new, one
entry here.

Factories (keyword arguments, all of them given):

* a driver: ``factory(arg, *, built, clock) -> RobotDriver``, ``arg`` the text after the colon or
  None, ``built`` the run's parts (:class:`ravs_joint.sim.build.Built`: robot, camera, spec),
  ``clock`` the run's :mod:`clock <.clock>`, on which its states' times must be. Its ``T_R`` is
  the period the loop runs at; ``read_state`` and ``send_velocity`` must return within a fraction
  of it.
* a source: ``factory(arg, *, built, clock, driver) -> FrameSource``: capture times on ``clock``
  (``next_capture`` known ahead, or None with a blocking ``grab`` that returns the newest frame);
  a ``skip()`` lets the frame thread drop a frame it has fallen behind on.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Any, Callable, Mapping

from ..errors import ConfigError

#: An entry's argument: none, optional or required.
NO_ARG, OPTIONAL_ARG, REQUIRED_ARG = "none", "optional", "required"


@dataclass(frozen=True)
class Entry:
    """One kind of driver or source: its argument (``arg``: none | optional | required, named
    ``metavar`` in messages), its factory (``"module:function"``) and a one-line description."""

    factory: str
    arg: str = NO_ARG
    metavar: str = ""
    help: str = ""

    def form(self, kind: str) -> str:
        """``kind``, ``kind:ARG`` or ``kind[:ARG]`` as the help shows it."""
        return {NO_ARG: kind, REQUIRED_ARG: f"{kind}:{self.metavar}", OPTIONAL_ARG: f"{kind}[:{self.metavar}]"}[self.arg]


DRIVERS: dict[str, Entry] = {
    "sim": Entry("ravs_joint.realtime.factories:sim_driver", help="the kinematic simulated robot in real time (dry run)"),
    "mujoco": Entry("ravs_joint.sim.mujoco.realtime:realtime_driver",
                    help="MuJoCo physics in real time (pip install ravs-joint[mujoco]); its camera: --camera-source"),
    "ur": Entry("ravs_joint.drivers.ur:realtime_driver", REQUIRED_ARG, "HOST", "a Universal Robots arm over RTDE (ur_rtde)"),
}

SOURCES: dict[str, Entry] = {
    "render": Entry("ravs_joint.realtime.factories:render_source",
                    help="the project's renderer draws the scene from the simulated robot's camera"),
    "replay": Entry("ravs_joint.realtime.factories:replay_source", REQUIRED_ARG, "PATH",
                    "a recorded image folder or video with its timestamps (ravs_joint.sources.replay)"),
    "realsense": Entry("ravs_joint.sources.realsense:realtime_source", OPTIONAL_ARG, "SERIAL",
                       "an Intel RealSense colour stream (pyrealsense2)"),
    "basler": Entry("ravs_joint.sources.basler:realtime_source", OPTIONAL_ARG, "SERIAL",
                    "a Basler camera (pypylon)"),
    "mujoco": Entry("ravs_joint.sim.mujoco.realtime:realtime_source",
                    help="MuJoCo renders the wrist camera of --driver mujoco"),
}


@dataclass(frozen=True)
class Choice:
    """A parsed ``--driver`` or ``--camera-source``: its ``kind``, its ``arg`` (None when not
    given) and the ``text`` as given."""

    kind: str
    arg: str | None
    text: str


def forms(registry: Mapping[str, Entry]) -> str:
    """``sim | mujoco | ur:HOST``: the forms of a registry, for help and messages."""
    return " | ".join(e.form(k) for k, e in registry.items())


def parse_choice(text: str, registry: Mapping[str, Entry], option: str) -> Choice:
    """``text`` as a choice of ``registry``.

    Raises:
        ConfigError: an unknown kind, a missing or unexpected argument (one line naming ``option``).
    """
    kind, colon, arg = str(text).partition(":")
    entry = registry.get(kind)
    if entry is None:
        raise ConfigError(f"{option} {text!r}: unknown (known: {forms(registry)})")
    if entry.arg == NO_ARG and colon:
        raise ConfigError(f"{option} {text!r}: {kind} takes no argument (write {kind})")
    if entry.arg == REQUIRED_ARG and not arg:
        raise ConfigError(f"{option} {text!r}: {kind} needs its {entry.metavar} (write {entry.form(kind)})")
    return Choice(kind, arg or None, str(text))


def factory_of(choice: Choice, registry: Mapping[str, Entry], option: str) -> Callable[..., Any]:
    """The factory of ``choice``, imported now.

    Raises:
        ConfigError: ``option KIND: not available in this build (why)``, one line.
    """
    target = registry[choice.kind].factory
    module, _, name = target.partition(":")
    try:
        return getattr(importlib.import_module(module), name)
    except ImportError as exc:
        why = f"no module {exc.name}" if isinstance(exc, ModuleNotFoundError) and exc.name else str(exc).splitlines()[0]
    except AttributeError:
        why = f"{module} has no {name}"
    raise ConfigError(f"{option} {choice.kind}: not available in this build ({why})")
