"""``python -m mapping_assignment CASE``: run mapping.py on a case and draw its maps."""

import sys

from .run_command import main

sys.exit(main())
