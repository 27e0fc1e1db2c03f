"""The staff's side of the mapping assignment kit: the grader (the solutions are in ``reference/``).

``python -m grader grade SUBMISSION...`` runs each submission in a sandbox
on the cases of ``testcases/`` (or those given), scores it as the course's
Kattis judge did and writes the table, records, gradebook and pictures
(see ``grader.cli``); the noise level's cases are scored against their
truth, apart from the course's points (``grader.noise_grading``).
"""

__all__ = [
    "audit",
    "batch",
    "captured_output",
    "cgroup",
    "child",
    "child_limits",
    "child_pool",
    "cli",
    "config",
    "course_cases",
    "difference_pictures",
    "expected",
    "feedback",
    "gradescope_results",
    "grading",
    "jail",
    "limits",
    "monitor",
    "noise_feedback",
    "noise_grading",
    "noise_score",
    "noise_truth",
    "protocol",
    "report",
    "results",
    "run_cpu",
    "run_failure",
    "run_judging",
    "run_phases",
    "safe_text",
    "sandbox",
    "sandbox_check",
    "sandbox_check_channels",
    "sandbox_probes",
    "scan_watch",
    "scoring",
    "seccomp_filter",
    "submissions",
    "suite",
    "table",
    "uid_claims",
    "uid_sandbox",
    "verdict",
]
