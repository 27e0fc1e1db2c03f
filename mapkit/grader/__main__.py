"""``python -m mapkit.grader grade SUBMISSION...``: see ``mapkit.grader.cli``."""

import sys

from mapkit.grader.cli import main
from mapkit.grader.staff import staff_tools

sys.exit(main(staff=staff_tools()))
