"""Everything secret in one place: the course's solutions, which no shipped file imports.

``mapkit/reference/mapping.py`` is the readable model answer (loaded as a
submission, never imported), ``mapkit.reference.fast`` the same solution in numpy,
and ``mapkit.reference.outputs`` computes a case's expected outputs with it.
``mapkit/reference/vectorized_mapping.py`` is the solution once more, as a fast
course-API submission, and ``mapkit.reference.catalogue`` the known mistakes
students make, each that file with one snippet changed, which
``python -m mapkit.grader audit`` grades on the cases. The
student kit, the Gradescope autograder and the Kattis judge are selected by
``mapkit.shipping.closure``, which refuses any file of this package unless a build
asks for it by name for the judges' own submissions.

The grader's command line gets ``mapkit.reference.outputs`` (to grade a raw
log that has no ``expected/``) and the audit through ``mapkit.grader.staff``;
a copy of the grader without this package grades case directories only.
"""

__all__: list[str] = []
