"""The one base of the reference package's errors: a solution or a mistake made from it cannot be used as asked.

Each module raises its own subclass, whose message says which and what to
do: ``ReferenceMapsError`` (``mapkit.reference.fast``: a log line the
vectorized reference cannot map, a non-finite or absurdly far pose or
hit) and ``CatalogueError`` (``mapkit.reference.catalogue``: a mistake
that does not apply to the base solution, or an unknown name). A caller
that only needs to know that the reference could not give what it asked
for catches ``ReferenceSolutionError`` (not ``ReferenceError``: that is
Python's own, of weak references). It is a ``ValueError``, as both
subclasses always were.

>>> from mapkit.reference.catalogue import CatalogueError
>>> issubclass(CatalogueError, ReferenceSolutionError) and issubclass(ReferenceSolutionError, ValueError)
True
"""

from __future__ import annotations

__all__ = ["ReferenceSolutionError"]


class ReferenceSolutionError(ValueError):
    """A reference solution, or a mistake made from it, cannot be used as asked; the message says what to do."""
