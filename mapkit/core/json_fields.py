"""The kit's small JSON files read field by field, each refusal naming the file and the field.

Every reader of a case's or a kit's JSON file (``case.json``,
``touched_bounds.json``, ``scan_changes.json``, ``noise_scores.json``,
``course_cases.json``, a term's ``term.json``) takes its checks from here,
and raises its own error type (``error``) with the message these build.
JSON's ``true`` is an ``int`` to Python, but no count: it is refused where a
number is wanted.

>>> json_object('{"scans": 2}', "b.json", ValueError)
{'scans': 2}
>>> json_object('{"scans": 2', "b.json", ValueError)
Traceback (most recent call last):
...
ValueError: b.json:1: not valid JSON (Expecting ',' delimiter)
>>> whole_number(True, "b.json: scans", ValueError)
Traceback (most recent call last):
...
ValueError: b.json: scans must be a whole number >= 0, not True
>>> cell_box([0, 1, 4, 2], "b.json: bounds[0]", 5, 3, ValueError), cell_box(None, "", 5, 3, ValueError)
((0, 1, 4, 2), None)
>>> cell_box([0, 1, 5, 2], "b.json: bounds[0]", 5, 3, ValueError)
Traceback (most recent call last):
...
ValueError: b.json: bounds[0] is [0, 1, 5, 2], outside the 5x3 map or min > max
"""

from __future__ import annotations

import json
import math
from collections.abc import Collection
from typing import Any

from mapkit.core.cells import Bounds

__all__ = ["ErrorType", "cell_box", "exact_keys", "finite_number", "is_whole_number", "json_object", "whole_number"]

ErrorType = type[Exception]


def json_object(text: str, source: str, error: ErrorType, what: str = "an object") -> dict[str, Any]:
    """``text``, the content of the file ``source``, parsed as a JSON object; ``what`` names it in the refusal."""
    try:
        document = json.loads(text)
    except json.JSONDecodeError as err:
        raise error(f"{source}:{err.lineno}: not valid JSON ({err.msg})") from None
    if not isinstance(document, dict):
        raise error(f"{source}: expected {what}, not {type(document).__name__}")
    return document


def exact_keys(document: dict[str, Any], keys: Collection[str], source: str, error: ErrorType) -> None:
    """Refuse ``document`` unless its keys are exactly ``keys``."""
    if set(document) != set(keys):
        listed = ", ".join(f'"{key}"' for key in keys)
        raise error(f"{source}: expected an object with exactly the keys {listed}")


def is_whole_number(value: object, minimum: int = 0) -> bool:
    """Whether ``value`` is an ``int`` (not a ``bool``) of at least ``minimum``."""
    return isinstance(value, int) and not isinstance(value, bool) and value >= minimum


def whole_number(value: object, where: str, error: ErrorType, minimum: int = 0) -> int:
    """``value`` when it is a whole number >= ``minimum``; else ``error`` saying so of ``where``."""
    if not isinstance(value, int) or isinstance(value, bool) or value < minimum:
        raise error(f"{where} must be a whole number >= {minimum}, not {value!r}")
    return value


def finite_number(value: object, where: str, error: ErrorType) -> float:
    """``value`` when it is a finite int or float (not a ``bool``); else ``error`` saying so of ``where``."""
    if not isinstance(value, int | float) or isinstance(value, bool) or not math.isfinite(value):
        raise error(f"{where} must be a finite number, not {value!r}")
    return value


def cell_box(entry: object, where: str, width: int, height: int, error: ErrorType) -> Bounds | None:
    """``[min_x, min_y, max_x, max_y]`` inside a ``width`` x ``height`` map as ``Bounds``; ``null`` as None."""
    if entry is None:
        return None
    if not (isinstance(entry, list) and len(entry) == 4 and all(is_whole_number(value) for value in entry)):
        raise error(f"{where} is {entry!r}, expected null or [min_x, min_y, max_x, max_y] of whole numbers")
    min_x, min_y, max_x, max_y = entry
    if not (min_x <= max_x < width and min_y <= max_y < height):
        raise error(f"{where} is {entry!r}, outside the {width}x{height} map or min > max")
    return (min_x, min_y, max_x, max_y)
