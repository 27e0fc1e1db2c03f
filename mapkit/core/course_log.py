"""The course's text log: one line per laser scan, paired with its odometry.

A line reads::

    seq, stamp_ns, frame, px, py, pz, qx, qy, qz, qw; seq, stamp_ns, frame,
    angle_min, angle_max, angle_increment, time_increment, scan_time,
    range_min, range_max, [r0 r1 ... rn], [i0 i1 ... in]

(on one line; the intensities list is optional). Every field and every
list item is one token, with any whitespace around it; ranges may be ``inf``
or ``nan``. A number is what numpy's text reader (``np.fromstring``) reads
as one: ``1_0``, which Python's ``float`` would read, is not one.

``parse_log_text`` reads a log line by line, each line from left to right,
and stops at the first field that is wrong with an error that names the
file, the line and the field.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import NamedTuple

import numpy as np

from mapkit.core.atomic_write import write_text_atomically
from mapkit.core.errors import CoreError

__all__ = [
    "ODOM_FIELDS",
    "SCAN_FIELDS",
    "SCAN_VALUE_FIELDS",
    "LogFormatError",
    "ScanRecord",
    "format_float",
    "format_record",
    "parse_log",
    "parse_log_text",
    "write_log",
]


class LogFormatError(CoreError):
    """A line of a course log is not in the course's format.

    The message starts ``file:line:`` and names the field that is wrong.
    """


class ScanRecord(NamedTuple):
    """One line of a log: the odometry pose and the scan taken there."""

    line: int
    odom_seq: int
    odom_stamp_ns: int
    odom_frame: str
    position: tuple[float, float, float]
    orientation: tuple[float, float, float, float]  # x, y, z, w
    scan_seq: int
    scan_stamp_ns: int
    scan_frame: str
    angle_min: float
    angle_max: float
    angle_increment: float
    time_increment: float
    scan_time: float
    range_min: float
    range_max: float
    ranges: np.ndarray
    intensities: np.ndarray

    def scan_values(self) -> tuple[float, float, float, float, float, float, float]:
        """The scan's seven numbers (``SCAN_VALUE_FIELDS``), in the log's (and LaserScan's) order."""
        return (
            self.angle_min,
            self.angle_max,
            self.angle_increment,
            self.time_increment,
            self.scan_time,
            self.range_min,
            self.range_max,
        )


# The scan's seven numbers, angle_min to range_max: the fields of ScanRecord
# between the scan's frame and its ranges. The simulator's and the bag tools'
# scan types take their fields from this list too.
SCAN_VALUE_FIELDS: tuple[str, ...] = ScanRecord._fields[9:16]
# The fields of a line, as its error messages name them.
ODOM_FIELDS = ("seq", "stamp", "frame", "px", "py", "pz", "qx", "qy", "qz", "qw")
SCAN_FIELDS = ("seq", "stamp", "frame", *SCAN_VALUE_FIELDS)


# From numpy 2.3 on, np.fromstring raises at a token it cannot read; before, it
# warns and returns the numbers before that token.
_READER_RAISES = np.lib.NumpyVersion(np.__version__) >= "2.3.0"


class _LineError(Exception):
    """What is wrong with one line; ``parse_log_text`` adds the file and the line number."""


def parse_log(path: str | os.PathLike[str]) -> list[ScanRecord]:
    """Read a course log file; raises ``LogFormatError`` naming file and line."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as err:
        raise LogFormatError(f"{path}: not a text file ({err.reason} at byte {err.start})") from None
    return parse_log_text(text, source=str(path))


def parse_log_text(text: str, source: str = "<log>") -> list[ScanRecord]:
    """Parse the text of a course log; blank lines are skipped.

    >>> line = "1, 5, odom, 1.0, 2.0, 0, 0, 0, 0, 1; 2, 7, base_scan, 0, 6.28, 3.14, 0, 0, 0.12, 3.5, [1.5 inf], []"
    >>> record, = parse_log_text(line)
    >>> record.position, record.scan_frame, record.ranges
    ((1.0, 2.0, 0.0), 'base_scan', array([1.5, inf]))
    >>> parse_log_text("1, 5, odom, 1.0")
    Traceback (most recent call last):
    ...
    mapkit.core.course_log.LogFormatError: <log>:1: missing ';' between the odometry and the scan
    """
    records = []
    for number, line in enumerate(text.splitlines(), start=1):
        if not line.strip():
            continue
        try:
            records.append(_parse_line(line, number))
        except _LineError as problem:
            raise LogFormatError(f"{source}:{number}: {problem}") from None
    return records


def _parse_line(line: str, number: int) -> ScanRecord:
    """The record of one line, numbered ``number``; raises ``_LineError`` at its first field that is wrong."""
    semicolon = line.find(";")
    if semicolon < 0 or line.find(";", semicolon + 1) >= 0:
        raise _LineError(_semicolon_problem(line.count(";")))

    odom = line[:semicolon].split(",")
    if len(odom) != len(ODOM_FIELDS):
        raise _LineError(f"odometry has {len(odom)} fields, expected {len(ODOM_FIELDS)} ({', '.join(ODOM_FIELDS)})")
    odom_seq = _whole_number("odometry", "seq", odom[0])
    odom_stamp = _whole_number("odometry", "stamp", odom[1])
    odom_frame = _frame("odometry", odom[2])
    pose = _field_numbers("odometry", ODOM_FIELDS[3:], odom[3:])

    opening = line.find("[", semicolon)
    if opening < 0 or line.find("]", semicolon, opening) >= 0:
        raise _LineError("missing '[' before the scan's ranges")
    # The scan's fields end with a comma before the '[', so the last part is blank.
    scan = line[semicolon + 1 : opening].split(",")
    if scan[-1].strip() or len(scan) - 1 != len(SCAN_FIELDS):
        raise _LineError(_scan_fields_problem(scan))
    scan_seq = _whole_number("scan", "seq", scan[0])
    scan_stamp = _whole_number("scan", "stamp", scan[1])
    scan_frame = _frame("scan", scan[2])
    # Seven numbers: the field count was checked above.
    angle_min, angle_max, angle_increment, time_increment, scan_time, range_min, range_max = _field_numbers(
        "scan", SCAN_VALUE_FIELDS, scan[3:-1]
    )

    closing = line.find("]", opening)
    if closing < 0:
        raise _LineError("unclosed '[' in the scan's ranges")
    ranges = _list_numbers("range", "ranges", line[opening + 1 : closing])
    intensities = _intensities(line[closing + 1 :])
    return ScanRecord(
        number,
        odom_seq,
        odom_stamp,
        odom_frame,
        (pose[0], pose[1], pose[2]),
        (pose[3], pose[4], pose[5], pose[6]),
        scan_seq,
        scan_stamp,
        scan_frame,
        angle_min,
        angle_max,
        angle_increment,
        time_increment,
        scan_time,
        range_min,
        range_max,
        ranges,
        intensities,
    )


def _semicolon_problem(count: int) -> str:
    if count == 0:
        return "missing ';' between the odometry and the scan"
    return f"{count} ';' on one line, expected 1 between the odometry and the scan"


def _scan_fields_problem(scan: list[str]) -> str:
    found = len(scan) if scan[-1].strip() else len(scan) - 1
    return f"scan has {found} fields before the ranges, expected {len(SCAN_FIELDS)} ({', '.join(SCAN_FIELDS)})"


def _whole_number(part: str, name: str, field: str) -> int:
    text = field.strip()
    # int() reads what the format allows (a sign and decimal digits) and also "1_000", which it does not.
    if "_" not in text:
        try:
            return int(text)
        except ValueError:
            pass
    raise _LineError(f"{part} field {name!r} is not a whole number: {text!r}")


def _frame(part: str, field: str) -> str:
    text = field.strip()
    if not text:
        raise _LineError(f"{part} field 'frame' is empty")
    if len(text.split()) > 1:
        raise _LineError(f"{part} field 'frame' has a space in it: {text!r}")
    if "[" in text or "]" in text:
        raise _LineError(f"{part} field 'frame' has a bracket in it: {text!r}")
    return text


def _field_numbers(part: str, names: Sequence[str], fields: Sequence[str]) -> list[float]:
    """The numbers of ``fields``, one per field; else the first field that is not one number."""
    text = ",".join(fields)
    if text.isascii() and "n" not in text and "N" not in text and "_" not in text:
        # No inf or nan (each spelling has an n), no '_': here numpy's reader passes each field to
        # PyOS_string_to_double, as float() does, so float() reads the same numbers, only faster.
        try:
            return list(map(float, fields))
        except ValueError:
            pass
    # Stripped and joined by commas, each field reads as one number or the read fails: an empty
    # field leaves two commas together, which numpy refuses, or a trailing one, a number short.
    values = _read_numbers(",".join(map(str.strip, fields)), ",", len(fields))
    if values is not None:
        numbers: list[float] = values.tolist()
        return numbers
    for name, field in zip(names, fields, strict=True):
        if not _is_number(field.strip()):
            raise _LineError(f"{part} field {name!r} is not a number: {field.strip()!r}")
    raise _LineError(f"{part} fields {names[0]} to {names[-1]} do not read as {len(names)} numbers")


def _intensities(rest: str) -> np.ndarray:
    """The optional intensities list in ``rest``, the text after the ranges' ``]``: ``, [i0 i1 ...]``."""
    comma, opening, after = rest.partition("[")
    if comma.strip() != "," or not opening:
        return _no_intensities(rest)
    inside, closing, tail = after.partition("]")
    if not closing:
        raise _LineError("unclosed '[' in the scan's intensities")
    if tail.strip():
        raise _LineError(f"unexpected text after the intensities: {tail.strip()[:20]!r}")
    return _list_numbers("intensity", "intensities", inside)


def _no_intensities(rest: str) -> np.ndarray:
    """No intensities if ``rest`` is blank; else what is wrong with what follows the ranges."""
    rest = rest.strip()
    if not rest:
        return np.empty(0)
    if not rest.startswith(","):
        raise _LineError(f"unexpected text after the ranges: {rest[:20]!r}")
    raise _LineError(f"expected '[' to open the intensities, found {rest[1:].lstrip()[:20]!r}")


def _list_numbers(name: str, plural: str, text: str) -> np.ndarray:
    """The numbers of one of the scan's lists; else the first of its tokens that is not a number."""
    if not text.strip():
        # np.fromstring reads a blank string as [-1.0].
        return np.empty(0)
    values = _read_numbers(text, " ")
    if values is not None:
        return values
    tokens = text.split()
    for index, token in enumerate(tokens):
        if not _is_number(token):
            raise _LineError(f"{name} {index} is not a number: {token!r}")
    # Each token is a number: they are parted by a space numpy's reader does not know (e.g. a no-break space).
    values = _read_numbers(" ".join(tokens), " ", len(tokens))
    if values is None:
        raise _LineError(f"the scan's {plural} do not read as {len(tokens)} numbers")
    return values


def _read_numbers(text: str, sep: str, count: int | None = None) -> np.ndarray | None:
    """The numbers of ``text`` parted by ``sep`` and spaces, if there are ``count`` (None: any) and nothing else."""
    if _READER_RAISES:
        try:
            values = np.fromstring(text, sep=sep)
        except ValueError:
            return None
        return values if count is None or values.size == count else None
    # This reader stops without raising where it cannot read, so a 0 put after the text's tokens
    # is read only if all of them were.
    tokens = len(text.split()) if count is None else count
    try:
        values = np.fromstring(f"{text}{sep}0", sep=sep)
    except (ValueError, DeprecationWarning):  # the warning is an error where warnings are errors
        return None
    return values[:-1] if values.size == tokens + 1 else None


def _is_number(text: str) -> bool:
    """Whether numpy's reader reads ``text`` as exactly one number."""
    return len(text.split()) == 1 and _read_numbers(text, " ", 1) is not None


def format_float(value: float) -> str:
    """Write a number as the course's logs do (Python 2's ``str``: 12 digits).

    >>> format_float(2.866675853729248), format_float(0.0), format_float(float("inf"))
    ('2.86667585373', '0.0', 'inf')
    """
    if math.isnan(value):
        return "nan"
    text = f"{value:.12g}"
    if text.lstrip("-").isdigit():
        text += ".0"
    return text


def format_record(record: ScanRecord) -> str:
    """One log line (without its newline) for ``record``."""
    odom = [str(record.odom_seq), str(record.odom_stamp_ns), record.odom_frame]
    odom += [format_float(v) for v in (*record.position, *record.orientation)]
    scan = [str(record.scan_seq), str(record.scan_stamp_ns), record.scan_frame]
    scan += [format_float(v) for v in record.scan_values()]
    ranges = " ".join(format_float(v) for v in np.asarray(record.ranges, dtype=float).tolist())
    intensities = " ".join(format_float(v) for v in np.asarray(record.intensities, dtype=float).tolist())
    return f"{', '.join(odom)}; {', '.join(scan)}, [{ranges}], [{intensities}]"


def write_log(path: str | os.PathLike[str], records: Iterable[ScanRecord]) -> None:
    """Write a course log atomically: a reader sees the old file or the whole new one."""
    path = Path(path)
    text = "".join(format_record(record) + "\n" for record in records)
    write_text_atomically(path, text)
