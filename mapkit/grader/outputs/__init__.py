"""What the grader writes for people and platforms: the table, records, gradebook, Gradescope and feedback."""

__all__ = [
    "difference_pictures",
    "feedback",
    "gradescope_results",
    "noise_feedback",
    "report",
    "table",
]
