"""The occupancy-grid mapping assignment kit's own code, in one namespace.

The layers, bottom up (``tests/test_layers.py`` holds every import to them):

* ``mapkit.core``: cells, the case folder format, the course log, the run-facts protocol;
* ``mapping_assignment`` (beside this package: its name is the students'), and ``mapkit.grader.sandbox``;
* ``mapkit.grader.judge`` and ``mapkit.grader.levels``;
* ``mapkit.grader.outputs``;
* the applications: ``mapkit.grader`` (its CLI), ``mapkit.reference``, the builders
  (``mapkit.shipping``, ``mapkit.student_kit``, ``mapkit.gradescope``, ``mapkit.kattis``),
  and, outside the installed packages, ``scripts/`` and ``bench/``.
"""

__all__ = [
    "core",
    "grader",
    "gradescope",
    "kattis",
    "reference",
    "shipping",
    "student_kit",
]
