"""The one base of the student kit's build errors: the kit cannot be made from this repository.

Each step of the kit build raises its own subclass, whose message names the
file (and the line) and what to fix: ``ContentsError``
(``mapkit.student_kit.contents``: a file the kit needs is missing, or
imports what it must not), ``TemplateError``
(``mapkit.student_kit.template``: a README or Makefile template is
malformed), ``HintsError`` (``mapkit.student_kit.hint_levels``) and
``RaytraceStubError`` (``mapkit.student_kit.raytrace_stub``): the student
file is not shaped as the hint level or the stub needs.
``mapkit.student_kit.build`` turns each into the ``BuildError`` its command
line reports; ``StudentKitError`` is one itself (and so a ``ValueError``),
so a caller of the steps that catches ``BuildError`` catches these too.

The raytrace check's ``SegmentDataError`` is not one of them: the kit
ships ``raytrace_check.py`` as a module of ``mapping_assignment``, and its
error is the students' package's (``mapping_assignment.errors``).

>>> from mapkit.shipping.errors import BuildError
>>> from mapkit.student_kit.template import TemplateError
>>> issubclass(TemplateError, StudentKitError) and issubclass(StudentKitError, BuildError)
True
"""

from __future__ import annotations

from mapkit.shipping.errors import BuildError

__all__ = ["StudentKitError"]


class StudentKitError(BuildError):
    """A step of the kit build cannot be done; the message names the file, the line and what to fix."""
