"""``python -m mapkit.grader grade SUBMISSION...``: see ``mapkit.grader.cli``."""

import sys

from mapkit.grader.cli import main

sys.exit(main())
