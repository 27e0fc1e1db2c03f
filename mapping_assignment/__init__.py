"""The student's side of the mapping assignment kit.

``mapping.py`` is the file to edit; ``python -m mapping_assignment CASE``
runs it on a case and draws the maps it builds, and ``replay.html``, the
run scan by scan (``replay``).
"""

__all__ = [
    "bag_errors",
    "course_imports",
    "errors",
    "first_difference",
    "grid_map",
    "local",
    "messages",
    "nav2_map",
    "replay",
    "ros_bag",
    "ros_cells",
    "ros_outputs",
    "run_bag",
    "run_command",
    "runner",
    "scan_geometry",
    "submission",
]
