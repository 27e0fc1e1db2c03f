"""The one base of the builders' errors: a build cannot be made from this repository.

Every builder raises ``BuildError`` itself for what its own checks find
(the student kit, ``mapkit.student_kit.build``; the Gradescope autograder,
``mapkit.gradescope.build``; the Kattis package,
``mapkit.shipping.kattis_build``), and the parts they share raise a
subclass: ``ClosureError`` (``mapkit.shipping.closure``: a module cannot go
into a build), ``CaseFilesError`` (``mapkit.shipping.kattis_cases``: a case
cannot go into the Kattis package) and the student kit's ``StudentKitError``
(``mapkit.student_kit.errors``). The message names the file and what to do;
``mapkit.shipping.build_command.run_build`` prints it and exits 1, having
written nothing. ``BuildError`` is a ``ValueError``, as it always was.

>>> from mapkit.shipping.closure import ClosureError
>>> issubclass(ClosureError, BuildError) and issubclass(BuildError, ValueError)
True
"""

from __future__ import annotations

__all__ = ["BuildError"]


class BuildError(ValueError):
    """A build cannot be made from this repository; the message names the file and what to do."""
