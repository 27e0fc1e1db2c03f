"""The levels a case is graded at: the course's E and C levels, and the noise level."""

__all__ = [
    "noise_grading",
    "noise_score",
    "noise_truth",
]
