"""The student kit: ``python -m mapkit.student_kit.build`` turns this repository into the zip students get.

See ``mapkit.student_kit.contents`` for exactly what goes into the kit and why.
"""

__all__ = [
    "build",
    "contents",
    "errors",
    "hint_levels",
    "leak_check",
    "raytrace_cases",
    "raytrace_check",
    "raytrace_stub",
    "template",
    "working_raytrace",
    "zip_file",
]
