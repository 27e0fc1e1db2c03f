"""The closed set of verdicts a case can get, as Kattis names them.

>>> Verdict("TLE").meaning
'time limit exceeded'
>>> [v.value for v in Verdict]
['AC', 'WA', 'RTE', 'TLE', 'MLE', 'JE']
"""

from __future__ import annotations

from enum import Enum

__all__ = ["Verdict"]


class Verdict(str, Enum):
    """What happened when a submission ran on one case."""

    AC = "AC"  # accepted: every point of the case
    WA = "WA"  # ran to the end, but not every point
    RTE = "RTE"  # raised, exited, crashed or broke the rules of the run
    TLE = "TLE"  # used more CPU or wall time than allowed
    MLE = "MLE"  # used more memory than allowed
    JE = "JE"  # the grader itself failed on this case

    @property
    def meaning(self) -> str:
        return _MEANINGS[self]

    @property
    def ran_to_end(self) -> bool:
        """True when the submission's maps were scored (AC or WA)."""
        return self in (Verdict.AC, Verdict.WA)


_MEANINGS = {
    Verdict.AC: "accepted",
    Verdict.WA: "wrong answer",
    Verdict.RTE: "run-time error",
    Verdict.TLE: "time limit exceeded",
    Verdict.MLE: "memory limit exceeded",
    Verdict.JE: "judge error",
}
