"""The mistakes to audit, as submission texts: the staff's catalogue (``mapkit.reference.catalogue``).

The catalogue is the solution with one line changed per entry, so it lives
with the solutions, which no build ships; nor does the audit, which the
grader's command line reaches only through ``mapkit.grader.staff``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal, NamedTuple

from mapkit.grader.audit.errors import AuditError
from mapkit.reference import catalogue

__all__ = ["CONTROL", "Entry", "Level", "load_entries"]

CONTROL = "no_mistake"  # the row of the base solution itself, which must score every point

Level = Literal["E", "C", "both"]


class Entry(NamedTuple):
    """One row of the audit: a mistake (or the control) and the submission that makes it."""

    name: str
    description: str
    step: str
    costs: Level | None  # None for the control
    text: str  # the submission's mapping.py


def load_entries(names: Sequence[str] | None = None) -> tuple[Entry, ...]:
    """The control, then every catalogue mistake (or those in ``names``, in the catalogue's order)."""
    try:
        mistakes = catalogue.select(names)
    except catalogue.CatalogueError as error:
        raise AuditError(str(error)) from None
    base = catalogue.BASE.read_text(encoding="utf-8")
    control = Entry(CONTROL, "the catalogue's base solution, unchanged", "", None, base)
    entries = [control]
    for mistake in mistakes:
        try:
            text = catalogue.mistake_text(base, mistake)
        except catalogue.CatalogueError as error:
            raise AuditError(str(error)) from None
        entries.append(Entry(mistake.name, mistake.description, mistake.step.value, mistake.costs, text))
    return tuple(entries)
