"""The student kit: ``python -m student_kit.build`` turns this repository into the zip students get.

See ``student_kit.contents`` for exactly what goes into the kit and why.
"""

__all__ = ["build", "contents", "leak_check", "raytrace_check", "raytrace_stub", "template", "zip_file"]
