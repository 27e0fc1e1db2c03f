"""The levels a case is graded at: how each runs a case, scores it, describes it and draws it.

``level`` is what every level provides (``Level``) and the one builder of
their results; ``registry`` lists the levels and says which takes a case.
``course`` is the course's E/C level (its pictures: ``difference_pictures``);
``noise`` the noise level, an extension scored against the truth of a
noisy run (``noise_score``, ``noise_truth``; its pictures: ``noise_pictures``).
What a level cannot score is a ``LevelError`` (``errors``).
"""

__all__ = [
    "course",
    "difference_pictures",
    "errors",
    "level",
    "noise",
    "noise_pictures",
    "noise_score",
    "noise_truth",
    "registry",
]
