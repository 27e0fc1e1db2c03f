"""The judge: the cases and submissions to grade, and one submission on one case, from its run to its points.

``suite`` finds the cases with their expected outputs and ``submissions``
the submissions with their files (what they cannot read is a ``JudgeError``,
``errors``); ``grading.grade_case`` runs one on one
case in the sandbox and judges it at the case's level (the noise level's
cases by ``mapkit.grader.levels``): ``scoring`` checks the facts the run
reported, ``score_texts`` says what failed and where, ``run_failure`` what
stopped a run, ``results`` holds what came of it, and ``run_phases`` is the
order a class's runs start in.
"""

__all__ = [
    "errors",
    "grading",
    "results",
    "run_failure",
    "run_judging",
    "run_phases",
    "score_texts",
    "scoring",
    "submissions",
    "suite",
]
