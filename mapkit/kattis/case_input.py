"""The input of a Kattis test case: the map's parameters, then the course log.

A ``.in`` file is what the judge's ``main.py`` reads on standard input::

    {"frame_id":"odom","resolution":0.025,"width":300,"height":300,...,"radius":5}
    0, 1000000000, odom, -1.0, -0.5, 0.0, ...; 0, 1002000000, base_scan, ... [1.404 ...], []
    ...

The first line is the JSON object of all eight ``MapParams`` fields, in their
order and spelled compactly; the rest is the case's ``case.txt`` as
``write_log`` writes it. ``parse_case_input(..., strict=True)`` (the input
validator) accepts only that canonical spelling, so an edited or damaged test
file is refused; ``main.py`` reads with ``strict=False``, which skips the
re-spelling check and so costs the student no time.

>>> from mapkit.core.case import COURSE_PARAMS
>>> params_line(COURSE_PARAMS)
'{"frame_id":"odom","resolution":0.025,"width":300,"height":300,"origin_x":-3.75,"origin_y":-3.75,"origin_yaw":0.0,"radius":5}'
"""

from __future__ import annotations

import json
import math
from typing import Any

from mapkit.core.case import MapParams
from mapkit.core.course_log import LogFormatError, ScanRecord, format_record, parse_log_text
from mapkit.kattis.errors import KattisError

__all__ = ["CaseInputError", "format_case_input", "params_line", "parse_case_input", "parse_params_line"]

_WHOLE_FIELDS = {"width": 1, "height": 1, "radius": 0}  # field: least value
_NUMBER_FIELDS = ("resolution", "origin_x", "origin_y", "origin_yaw")


class CaseInputError(KattisError):
    """A test case input is not in the format; the message names the source, the line and the field."""


def params_line(params: MapParams) -> str:
    """The first line of a case input (without its newline)."""
    return json.dumps(params._asdict(), separators=(",", ":"), allow_nan=False)


def format_case_input(params: MapParams, log_text: str) -> str:
    """The whole ``.in`` text for a map and the text of a course log (which ends with a newline)."""
    if not log_text.endswith("\n"):
        raise CaseInputError("the course log must end with a newline, as write_log writes it")
    return params_line(params) + "\n" + log_text


def _reject_constant(name: str) -> Any:
    raise ValueError(f"{name} is not a number JSON allows")


def _field(raw: dict[str, Any], key: str, where: str) -> Any:
    value = raw[key]
    if key == "frame_id":
        if not isinstance(value, str) or not value.strip() or value != value.strip():
            raise CaseInputError(f"{where}: 'frame_id' must be a non-empty name without surrounding spaces")
        return value
    if key in _WHOLE_FIELDS:
        least = _WHOLE_FIELDS[key]
        if type(value) is not int or value < least:
            raise CaseInputError(f"{where}: {key!r} must be a whole number >= {least}, not {value!r}")
        return value
    if type(value) not in (int, float) or not math.isfinite(value):
        raise CaseInputError(f"{where}: {key!r} must be a finite number, not {value!r}")
    if key == "resolution" and value <= 0:
        raise CaseInputError(f"{where}: 'resolution' must be positive, not {value!r}")
    return float(value)


def parse_params_line(line: str, source: str = "stdin", strict: bool = False) -> MapParams:
    """The map parameters of a case input's first line.

    >>> parse_params_line('{"frame_id":"odom","resolution":0.5,"width":4,"height":3,'
    ...                   '"origin_x":0,"origin_y":0,"origin_yaw":0,"radius":1}')
    MapParams(frame_id='odom', resolution=0.5, width=4, height=3, origin_x=0.0, origin_y=0.0, origin_yaw=0.0, radius=1)
    >>> parse_params_line('{"width":4}', "case.in")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    mapkit.kattis.case_input.CaseInputError: case.in:1: the map parameters must be exactly frame_id, ..., in that order
    """
    where = f"{source}:1"
    try:
        raw = json.loads(line, parse_constant=_reject_constant)
    except ValueError as error:
        raise CaseInputError(f"{where}: the first line must be the map parameters as JSON ({error})") from None
    if not isinstance(raw, dict) or list(raw) != list(MapParams._fields):
        raise CaseInputError(
            f"{where}: the map parameters must be exactly {', '.join(MapParams._fields)}, in that order"
        )
    params = MapParams(**{key: _field(raw, key, where) for key in MapParams._fields})
    if strict and params_line(params) != line:
        raise CaseInputError(f"{where}: the map parameters are not spelled as params_line writes them: {line[:120]!r}")
    return params


def _check_canonical_log(log_text: str, records: list[ScanRecord], source: str) -> None:
    lines = log_text.split("\n")
    if lines[-1] != "" or len(lines) - 1 != len(records):
        raise CaseInputError(f"{source}: the log must be one scan a line, no blank line, ending with a newline")
    for number, (line, record) in enumerate(zip(lines, records, strict=False), start=1):
        if format_record(record) != line:
            raise CaseInputError(
                f"{source}:{number}: the log line is not spelled as write_log writes it "
                "(extra spaces, other number formats?); rebuild the package from testcases/"
            )


def parse_case_input(text: str, source: str = "stdin", strict: bool = False) -> tuple[MapParams, list[ScanRecord]]:
    """The map parameters and the scans of a case input; ``CaseInputError`` naming the line when malformed.

    Log line numbers in ``ScanRecord.line`` (and in the errors) count from the
    first log line, as in the case's ``case.txt``. ``strict`` also requires the
    canonical spelling (see the module's docstring).
    """
    head, newline, log_text = text.partition("\n")
    if not newline:
        raise CaseInputError(f"{source}: expected the map parameters on the first line and the course log after it")
    params = parse_params_line(head, source, strict)
    try:
        records = parse_log_text(log_text, source=f"{source} (log)")
    except LogFormatError as error:
        raise CaseInputError(str(error)) from None
    if not records:
        raise CaseInputError(f"{source}: the course log after the first line holds no scan")
    if strict:
        _check_canonical_log(log_text, records, f"{source} (log)")
    return params, records
