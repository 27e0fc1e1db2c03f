"""What the audit's matrix says about the case set: what it misses, what only hidden cases show, what adds nothing.

A case catches a mistake when the mistake loses points on it. A mistake's
level (``mapkit.reference.catalogue``) says what it must cost:

* ``E``: the E points on at least one case;
* ``C``: the C point on at least one case, and the E points on none;
* ``both``: the E points on one case and the C point alone on another.

>>> from mapkit.grader.audit.matrix import CaseColumn, Outcome, Row
>>> cases = (CaseColumn("room", "public", False), CaseColumn("tour", "hidden", True))
>>> def row(name, costs, *losses):
...     outcomes = tuple(Outcome("WA", 11 - {"": 0, "C": 1, "E": 11}[loss], 11, loss, 0.1, "") for loss in losses)
...     return Row(name, "", "", costs, outcomes)
>>> found = find_findings(cases, [row("a", "E", "E", "E"), row("b", "C", "", "E"), row("c", "C", "", "")])
>>> found.uncaught, found.hidden_only, found.wrong_level, found.redundant_cases
(('c',), ('b',), (('b', 'costs the E points on tour; a C-level mistake must cost the C point alone'),), ('room',))
>>> found.failed, f"{found.public_share:.2f}"
(True, '0.33')
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple

from mapkit.grader import config
from mapkit.grader.audit.matrix import CaseColumn, Row

__all__ = ["Findings", "find_findings", "level_problem"]


class Findings(NamedTuple):
    uncaught: tuple[str, ...]  # mistakes no case catches: the audit fails
    hidden_only: tuple[str, ...]  # caught by hidden cases alone: students get no public feedback on them
    redundant_cases: tuple[str, ...]  # cases that catch nothing the other cases do not
    wrong_level: tuple[tuple[str, str], ...]  # (mistake, what it costs instead of its level)
    public_share: float | None  # the share of the catalogue the public cases catch; None without public cases
    mistakes: int

    @property
    def public_short(self) -> bool:
        """The public cases catch less of the catalogue than the rules ask (``config.AUDIT_MIN_PUBLIC_SHARE``)."""
        return self.public_share is not None and self.public_share < config.AUDIT_MIN_PUBLIC_SHARE

    @property
    def failed(self) -> bool:
        """The case set fails the audit: a mistake gets through, or public feedback covers too little."""
        return bool(self.uncaught) or self.public_short


def level_problem(row: Row, cases: Sequence[CaseColumn]) -> str:
    """How ``row``'s costs differ from its level, or "" when they match (or nothing catches it)."""
    e_cases = [case.name for case, outcome in zip(cases, row.outcomes, strict=True) if outcome.loss == "E"]
    c_cases = [case.name for case, outcome in zip(cases, row.outcomes, strict=True) if outcome.loss == "C"]
    if not e_cases and not c_cases:
        return ""
    if row.costs == "C" and e_cases:
        return f"costs the E points on {', '.join(e_cases)}; a C-level mistake must cost the C point alone"
    if row.costs in ("E", "both") and not e_cases:
        return f"costs only the C point (on {', '.join(c_cases)}); it must cost the E points on some case"
    if row.costs == "both" and not c_cases:
        return "costs the E points wherever it is caught; it should cost the C point alone on some case too"
    return ""


def find_findings(cases: Sequence[CaseColumn], rows: Sequence[Row]) -> Findings:
    """The findings of the matrix of ``rows`` (one per mistake) over ``cases``."""
    caught = {row.name: set(row.caught_by(cases)) for row in rows}
    hidden = {case.name for case in cases if case.hidden}
    public = [case for case in cases if not case.hidden]
    uncaught = tuple(name for name, by in caught.items() if not by)
    hidden_only = tuple(name for name, by in caught.items() if by and by <= hidden)
    # A case adds nothing when every mistake it catches is caught by another case too (or it catches none).
    redundant = tuple(case.name for case in cases if all(by - {case.name} for by in caught.values() if case.name in by))
    wrong = tuple((row.name, problem) for row in rows if (problem := level_problem(row, cases)))
    share = None
    if public and rows:
        share = sum(1 for by in caught.values() if by - hidden) / len(rows)
    return Findings(uncaught, hidden_only, redundant, wrong, share, len(rows))
