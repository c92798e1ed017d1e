"""The ``ravs-joint`` command.

Exit status: 0 the command finished (a run that did not converge still finished: the result
says so), 2 invalid input (one line naming the bad argument, file or field; no traceback),
1 an internal error (a bug: the traceback is printed).
"""

from __future__ import annotations

import sys
import traceback
from typing import Sequence

from ..errors import RavsError
from . import commands as c
from .parser import EXIT_INPUT, EXIT_INTERNAL, EXIT_OK, build_parser

__all__ = ["EXIT_INPUT", "EXIT_INTERNAL", "EXIT_OK", "build_parser", "main"]


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    handlers = {"servo": c.cmd_servo, "check-robot": c.cmd_check_robot, "demo": c.cmd_demo, "dataset": c.cmd_dataset,
                "train": c.cmd_train, "eval-detector": c.cmd_eval, "detect": c.cmd_detect, "bench": c.cmd_bench,
                "add-robot": c.cmd_add_robot, "run": c.cmd_run, "export-bag": c.cmd_export_bag}
    try:
        return handlers[args.command](args)
    except RavsError as exc:
        sys.stderr.write(f"ravs-joint {args.command}: error: {exc}\n")
        return EXIT_INPUT
    except KeyboardInterrupt:
        return 130
    except Exception:  # a bug: keep the traceback
        traceback.print_exc()
        return EXIT_INTERNAL
