"""The judge: one submission on one case, from the sandboxed run to a verdict and its points."""

__all__ = [
    "grading",
    "results",
    "run_failure",
    "run_judging",
    "run_phases",
    "scoring",
]
