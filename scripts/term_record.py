"""The recipe of a term's hidden set, kept beside its cases: ``testcases/hidden/term.json``.

``scripts.new_term`` writes it into the hidden folder it makes: the seed,
the scans per case it drew from, and each kept case's name and candidate
number. Installed with the cases, it lets ``make testcases`` regenerate
that set (and ``--check`` it) instead of the hidden cases of
``scripts.make_testcases.CASES``: a candidate is a function of the seed and
its number alone (``scripts.procedural.draw_candidate``).

>>> record = TermRecord(2027, (300, 900), (("pillared_room_half_turn_0", 0),))
>>> read_record_text(record_text(record), "term.json") == record
True
>>> read_record_text('{"seed": 1, "scans": [300, 900], "cases": [{"name": "a"}]}', "term.json")
Traceback (most recent call last):
...
scripts.term_record.TermRecordError: term.json: field cases[0].candidate must be a whole number >= 0, not None
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, NamedTuple

from mapkit.core.json_fields import json_object, whole_number
from scripts.errors import ScriptError

__all__ = [
    "RECORD_NAME",
    "TermRecord",
    "TermRecordError",
    "installed_record",
    "read_record",
    "read_record_text",
    "record_text",
]

RECORD_NAME = "term.json"  # in the hidden folder: an installed term's recipe


class TermRecordError(ScriptError, ValueError):
    """A term record cannot be read or no longer makes its cases; the message names the file and field."""


class TermRecord(NamedTuple):
    seed: int
    scans: tuple[int, int]  # the range each candidate's scans were drawn from
    cases: tuple[tuple[str, int], ...]  # (case name, candidate number), in the set's order


def record_text(record: TermRecord) -> str:
    document = {
        "about": "The recipe of this hidden set, made by python -m scripts.new_term; make testcases reads it.",
        "seed": record.seed,
        "scans": list(record.scans),
        "cases": [{"name": name, "candidate": index} for name, index in record.cases],
    }
    return json.dumps(document, indent=2) + "\n"


def _whole(value: Any, source: str, field: str) -> int:
    return whole_number(value, f"{source}: field {field}", TermRecordError)


def read_record_text(text: str, source: str) -> TermRecord:
    """The record in ``text``, the content of the file ``source``."""
    document = json_object(text, source, TermRecordError, "an object with seed, scans and cases")
    seed = _whole(document.get("seed"), source, "seed")
    scans = document.get("scans")
    if not isinstance(scans, list) or len(scans) != 2:
        raise TermRecordError(f"{source}: field scans must be [MIN, MAX]")
    low, high = (_whole(value, source, f"scans[{i}]") for i, value in enumerate(scans))
    cases = document.get("cases")
    if not isinstance(cases, list) or not cases:
        raise TermRecordError(f"{source}: field cases must be a non-empty list")
    kept = []
    for number, case in enumerate(cases):
        if not isinstance(case, dict) or not isinstance(case.get("name"), str):
            raise TermRecordError(f"{source}: field cases[{number}].name must be the case's folder name")
        kept.append((case["name"], _whole(case.get("candidate"), source, f"cases[{number}].candidate")))
    return TermRecord(seed, (low, high), tuple(kept))


def read_record(path: Path) -> TermRecord:
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        raise TermRecordError(f"{path}: cannot be read ({error})") from None
    return read_record_text(text, str(path))


def installed_record(hidden: Path) -> TermRecord | None:
    """The record of the term installed in the hidden folder ``hidden``, or None when its cases are the course's own."""
    path = hidden / RECORD_NAME
    return read_record(path) if path.is_file() else None
