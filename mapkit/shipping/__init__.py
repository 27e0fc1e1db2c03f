"""What leaves the repository: one file selector for every build, one list of what never ships.

``mapkit.shipping.closure`` picks a build's Python files by following the imports
of the programs it runs; ``mapkit.shipping.never_shipped`` names the paths no build
may hold. The student kit (``student_kit``), the Gradescope autograder
(``mapkit.gradescope.build``) and the Kattis package (``mapkit.kattis.build``) all choose
their code this way.
"""

__all__ = ["closure", "never_shipped"]
