"""The student's side of the mapping assignment kit.

``mapping.py`` is the file to edit; ``python -m mapping_assignment CASE``
runs it on a case and draws the maps it builds.
"""

__all__ = [
    "atomic_write",
    "case",
    "course_imports",
    "course_log",
    "grid_map",
    "local",
    "messages",
    "render",
    "runner",
    "scan_changes",
    "submission",
]
