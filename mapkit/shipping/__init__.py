"""What leaves the repository, the same way for every build: the file selector, the zip, the command line.

``mapkit.shipping.closure`` picks a build's Python files by following the
imports of the programs it runs; ``mapkit.shipping.never_shipped`` names the
paths no build may hold; ``mapkit.shipping.zip_file`` writes the same bytes
for the same files; ``mapkit.shipping.errors`` gives every builder its one
error type (``BuildError``) and ``mapkit.shipping.build_command`` its exit
codes. The student kit (``mapkit.student_kit.build``), the Gradescope
autograder (``mapkit.gradescope.build``) and the Kattis package
(``mapkit.shipping.kattis_build``) are built this way.
"""

__all__ = [
    "build_command",
    "closure",
    "errors",
    "kattis_build",
    "kattis_cases",
    "never_shipped",
    "zip_file",
]
