"""The audit's one error type: the message says what is wrong and what to do."""

__all__ = ["AuditError"]


class AuditError(RuntimeError):
    """The audit cannot run: no catalogue here, a case set that cannot be read, or a base that is not AC."""
