"""The audit's one error type: the message says what is wrong and what to do.

``AuditError`` is raised where the audit cannot run: the catalogue of
mistakes does not apply (``mapkit.grader.audit.catalogue``), the cases
cannot be read or the base solution itself loses points on one
(``mapkit.grader.audit.matrix``); ``mapkit.grader.audit.command`` prints it
and exits 2. It is one of the grader's errors and a ``RuntimeError``.

>>> from mapkit.grader.errors import GraderError
>>> issubclass(AuditError, GraderError) and issubclass(AuditError, RuntimeError)
True
"""

from __future__ import annotations

from mapkit.grader.errors import GraderError

__all__ = ["AuditError"]


class AuditError(GraderError, RuntimeError):
    """The audit cannot run: no catalogue here, a case set that cannot be read, or a base that is not AC."""
