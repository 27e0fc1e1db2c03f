"""The one base of the Kattis judge programs' errors: an input or an output is not in its format.

Each module raises its own subclass, whose message names the source, the
line or the field: ``CaseInputError`` (``mapkit.kattis.case_input``: a
test case input is not in the format) and ``ReportError``
(``mapkit.kattis.report_text``, and ``mapkit.kattis.judging`` reading one:
an output is not a report of the judge's ``main.py``, or not a true
account of a run). A caller that only needs to know that a file the judge
passes cannot be read catches ``KattisError``. It is a ``ValueError``, as
both subclasses always were. The package's builder ships this module to
the judge with the programs that import it.

>>> from mapkit.kattis.case_input import CaseInputError
>>> issubclass(CaseInputError, KattisError) and issubclass(KattisError, ValueError)
True
"""

from __future__ import annotations

__all__ = ["KattisError"]


class KattisError(ValueError):
    """An input or an output the judge passes is not in its format; the message names the source and the line."""
