"""``python -m mapkit.grader audit``: which known mistakes the graded cases catch, run as grading runs them.

``catalogue`` loads the staff's catalogue of mistakes (``mapkit.reference.catalogue``),
``matrix`` grades every mistake on every case through the grader's sandbox
and scoring, ``findings`` reads the matrix (mistakes no case catches, those
only hidden cases catch, cases that add nothing, mistakes that cost another
level than they should), ``report`` writes ``audit.md`` and ``audit.json``,
and ``command`` is the command line.
"""

__all__ = [
    "catalogue",
    "command",
    "errors",
    "findings",
    "matrix",
    "report",
]
