"""The one list of what no build may ship, and the solutions a leak check looks for.

``mapkit/reference/`` holds the course's solutions; ``scripts/`` regenerates expected
outputs from one; ``tests/`` and ``bench/`` are the staff's. Hidden cases
are not here: the autograder and the Kattis package must carry them to
grade, so each build says for itself whether it ships them
(``config.HIDDEN_SUITES``); the student kit never does.

>>> never_shipped("mapkit/reference/fast.py"), never_shipped("mapkit/grader/judge/suite.py")
(True, False)
"""

from __future__ import annotations

__all__ = ["NEVER_SHIPPED", "SOLUTIONS", "SOLUTION_SOURCES", "never_shipped"]

SOLUTIONS = "mapkit/reference/"
NEVER_SHIPPED: tuple[str, ...] = (SOLUTIONS, "scripts/", "tests/", "bench/")
# The files a leak check compares a build's text with, line by line.
SOLUTION_SOURCES: tuple[str, ...] = (
    "mapkit/reference/mapping.py",
    "mapkit/reference/fast.py",
    "mapkit/reference/counting.py",
    "mapkit/reference/vectorized_mapping.py",
)


def never_shipped(path: str, allowed: tuple[str, ...] = ()) -> bool:
    """True when ``path`` (relative to the repository, with ``/``) lies under ``NEVER_SHIPPED`` less ``allowed``."""
    return any(path.startswith(prefix) for prefix in NEVER_SHIPPED if prefix not in allowed)
