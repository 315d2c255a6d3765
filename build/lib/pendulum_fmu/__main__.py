"""python -m pendulum_fmu: the same as the command pendulum-fmu."""

import sys

from pendulum_fmu.cli import main

sys.exit(main())
