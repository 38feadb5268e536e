"""``python -m planner`` runs the fourier-plan command line."""

import sys

from planner.cli import main

sys.exit(main())
