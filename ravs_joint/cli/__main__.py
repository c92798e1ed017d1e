"""``python -m ravs_joint.cli``."""

import sys

from . import main

sys.exit(main())
