"""The one base of the data tools' errors: a script cannot make what it was asked for.

Each tool raises its own subclass, whose message names the argument, the
file or the field and what to do: ``ArgumentProblem``
(``scripts.make_case``: an argument that parsed but cannot be used),
``TermRecordError`` (``scripts.term_record``: a term record cannot be read
or no longer makes its cases), ``TermError`` (``scripts.new_term``: no set
of cases catches every mistake) and the LIDAR simulator's
``SimulatorError`` (``scripts.simulate.errors``). A caller that only needs
to know that a tool failed catches ``ScriptError``.

The subclasses keep the builtin bases their callers catch (``ValueError``,
``RuntimeError``), so ``ScriptError`` itself derives from ``Exception``
only.

>>> from scripts.term_record import TermRecordError
>>> issubclass(TermRecordError, ScriptError) and issubclass(TermRecordError, ValueError)
True
"""

from __future__ import annotations

__all__ = ["ScriptError"]


class ScriptError(Exception):
    """A data tool cannot make what it was asked for; the message names the argument or file and what to do."""
