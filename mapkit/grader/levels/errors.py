"""The one base of the levels' errors: a case cannot be scored at its level as its files say.

``NoiseBandError`` (``mapkit.grader.levels.noise_score``: a noisy case's
score bands leave no room for points) is the one subclass today. A caller
that only needs to know that a level could not score a case catches
``LevelError``; it is one of the grader's errors and a ``ValueError``.

>>> from mapkit.grader.errors import GraderError
>>> from mapkit.grader.levels.noise_score import NoiseBandError
>>> issubclass(NoiseBandError, LevelError), issubclass(LevelError, GraderError), issubclass(LevelError, ValueError)
(True, True, True)
"""

from __future__ import annotations

from mapkit.grader.errors import GraderError

__all__ = ["LevelError"]


class LevelError(GraderError, ValueError):
    """A case cannot be scored at its level as its files say; the message names the case and the file."""
