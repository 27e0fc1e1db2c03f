"""The one base of the core's errors: a file or a message in one of the kit's formats cannot be read.

Each reader raises its own subclass, whose message names the file (and the
line or field) and what to do: ``CaseError`` (a case folder or
``case.json``), ``LogFormatError`` (a course log), ``ExpectedError``
(``expected/``), ``ChangesError`` (``scan_changes.json``) and
``ChannelError`` (a run's report). A caller that only needs to know that a
case's files are unusable catches ``CoreError``.

>>> from mapkit.core.case import CaseError
>>> issubclass(CaseError, CoreError) and issubclass(CoreError, ValueError)
True
"""

from __future__ import annotations

__all__ = ["CoreError"]


class CoreError(ValueError):
    """A file or message in one of the kit's formats cannot be read; the message names it and the field."""
