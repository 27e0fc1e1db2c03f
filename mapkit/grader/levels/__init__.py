"""The noise level, graded beside the course's E and C levels: its grading, its score and its truth's files.

The E and C levels are the judge's own (``mapkit.grader.judge.grading``);
a noisy case is graded here, against the truth of its run.
"""

__all__ = [
    "noise_grading",
    "noise_score",
    "noise_truth",
]
