"""The Gradescope autograder of the mapping assignment: the zip (``mapkit.gradescope.build``) and what runs in it.

``python -m mapkit.gradescope.build`` makes ``dist/gradescope_autograder.zip``:
``setup.sh`` (run once, as root, when Gradescope builds the image: Python
and the pip packages), ``run_autograder`` (run per submission: grades
``/autograder/submission/mapping.py`` with ``mapkit.gradescope.autograde`` and
writes ``/autograder/results/results.json``), the grader, the student kit
and the graded cases with their expected outputs. The reference solutions
stay out of the zip: the expected outputs are precomputed.
"""

__all__ = [
    "autograde",
    "build",
    "errors",
]
