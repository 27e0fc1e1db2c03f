"""The one base of the Gradescope autograder's errors: what it reports to the student instead of a grade.

``SubmissionProblem`` (``mapkit.gradescope.autograde``) is raised when the
submission cannot be graded (no ``mapping.py`` or more than one, a
symbolic link, Python this interpreter cannot compile); the autograder
writes its message, which tells the student what to fix, as the results.
Any other exception means the grader broke. The builder's own errors are
``mapkit.shipping.errors.BuildError``, not these: the builder runs in the
staff's checkout, this package's errors on Gradescope. ``GradescopeError``
derives from ``Exception`` only, as ``SubmissionProblem`` always did.

>>> from mapkit.gradescope.autograde import SubmissionProblem
>>> issubclass(SubmissionProblem, GradescopeError)
True
"""

from __future__ import annotations

__all__ = ["GradescopeError"]


class GradescopeError(Exception):
    """The autograder cannot grade this submission; the message tells the student what to fix."""
