"""Errors a user can act on.

Every :class:`RavsError` is an input problem (a bad argument, file or field). The command line
prints it as one line and exits with status 2; anything else is a bug and keeps its traceback.
"""

from __future__ import annotations


class RavsError(ValueError):
    """Invalid input: the message names the argument, file or field and what is wrong."""


class ConfigError(RavsError):
    """A configuration value or file is missing, malformed or out of range."""


class RobotModelError(RavsError):
    """A robot description cannot be servoed (unknown frame, missing limits, too few DoF...)."""


class ImageError(RavsError):
    """An image given to a detector is not a BGR uint8 H×W×3 array (or cannot be read)."""


class DeviceError(RavsError):
    """A device (camera, robot controller) is missing, unreachable, refuses a setting, or its SDK
    (an optional extra) is not installed: the message says which and what to do."""


class CommandRefused(RuntimeError):
    """A driver refused a command that breaks the robot's limits (and brought the robot to rest).
    Not an input error: the servo core never sends one, so it is a bug and keeps its traceback."""
