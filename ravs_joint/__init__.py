"""ravs-joint: robot-agnostic visual servoing with joint-space planning that never breaks a limit.

Modules (ARCHITECTURE.md has the map): :mod:`robot` (any URDF), :mod:`camera`, :mod:`servo`
(the paper's equations), :mod:`planning` (Cartesian, joint and IBVS planners, the limit guard),
:mod:`perception` (OBB, detectors), :mod:`core` (the servo core and the protocols a world
implements), :mod:`sim` (the simulated world and one run), :mod:`sources` (recorded footage),
:mod:`experiments`, :mod:`cli`.
"""

__version__ = "0.1.0"
