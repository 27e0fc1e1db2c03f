"""The staff's side of the mapping assignment kit: the reference solution and the grader.

``python -m grader grade SUBMISSION...`` runs each submission in a sandbox
on the cases of ``testcases/`` (or those given), scores it as the course's
Kattis judge did and writes the table, records, gradebook and pictures
(see ``grader.cli``); the noise level's cases are scored against their
truth, apart from the course's points (``grader.noise_grading``).
"""

__all__ = [
    "batch",
    "channel",
    "child",
    "cli",
    "config",
    "expected",
    "feedback",
    "gradescope_results",
    "grading",
    "isolation",
    "limits",
    "monitor",
    "noise_feedback",
    "noise_grading",
    "noise_score",
    "noise_truth",
    "protocol",
    "report",
    "results",
    "run_judging",
    "sandbox",
    "scoring",
    "submissions",
    "suite",
    "verdict",
]
