"""The student's side of the mapping assignment kit.

``mapping.py`` is the file to edit; ``python -m mapping_assignment CASE``
runs it on a case and draws the maps it builds, and ``replay.html``, the
run scan by scan (``replay``).
"""

__all__ = [
    "atomic_write",
    "bag_errors",
    "case",
    "cells",
    "course_imports",
    "course_log",
    "first_difference",
    "grid_map",
    "local",
    "messages",
    "nav2_map",
    "render",
    "replay",
    "ros_bag",
    "ros_cells",
    "ros_outputs",
    "run_bag",
    "run_command",
    "run_facts",
    "runner",
    "scan_changes",
    "scan_geometry",
    "scan_report",
    "submission",
]
