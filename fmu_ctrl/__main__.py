"""Run the command line as ``python -m fmu_ctrl``."""

import sys

from fmu_ctrl.cli import main

sys.exit(main())
