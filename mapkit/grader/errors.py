"""The one base of the grader's errors: the grader cannot do what it was asked; the message says why.

Each part raises its own subclass, whose message names the file or the
path and what to do: ``CourseCasesError`` (``course_cases.json``,
``mapkit.grader.course_cases``), the judge's (``JudgeError``,
``mapkit.grader.judge.errors``: the cases or the submissions cannot be
read), the levels' (``LevelError``, ``mapkit.grader.levels.errors``: a case
cannot be scored at its level), the sandbox's (``SandboxError``,
``mapkit.grader.sandbox.errors``: a run cannot be isolated and limited as
it must) and the audit's
(``AuditError``, ``mapkit.grader.audit.errors``). A caller that only needs
to know that the grader could not go on catches ``GraderError``.

The subclasses keep the builtin bases their callers catch: ``ValueError``
for what cannot be read, ``RuntimeError`` for what cannot be done; so
``GraderError`` itself derives from ``Exception`` only. This module imports
nothing, so every layer of the grader, the sandbox's child in its jail too,
can derive from it (``tests/test_layers.py`` puts it in the lowest layer).

>>> from mapkit.grader.course_cases import CourseCasesError
>>> issubclass(CourseCasesError, GraderError) and issubclass(CourseCasesError, ValueError)
True
"""

from __future__ import annotations

__all__ = ["GraderError"]


class GraderError(Exception):
    """The grader cannot do what it was asked; the message names the file or the step and what to do."""
