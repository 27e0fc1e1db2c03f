"""Case parsing: the course's value-by-value split against ``parse_log_text``, on one log.

The baseline, ``parse_course_style``, does what the course's helper does
with a log line: ``split(';')``, the odometry part split on ``,``, the scan
part split at ``[``, ``int()``/``float()`` of every header value and
``[float(v) for v in ranges_text.split()]`` for the ranges (likewise the
intensities, when a line has them). It builds plain lists, less than
``parse_log_text``'s records with numpy arrays, which favours the baseline.

``build_records_only`` is the part of the work that no way of reading the
numbers can remove: it splits the text into lines and builds the records
from numbers read beforehand. Its time bounds the speed-up any parser that
returns these records can reach, however fast it reads numbers.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import NamedTuple

import numpy as np

from mapkit.core.course_log import ScanRecord, parse_log_text

from .timing import Timing, time_alternating

__all__ = [
    "CourseStyleLine",
    "ParseSpeed",
    "build_records_only",
    "measure_parse_speed",
    "parse_course_style",
    "same_values",
]


class CourseStyleLine(NamedTuple):
    """One line as the course's helper leaves it."""

    odom_ints: tuple[int, int]  # seq, stamp
    odom_frame: str
    pose: list[float]  # px, py, pz, qx, qy, qz, qw
    scan_ints: tuple[int, int]
    scan_frame: str
    scan_values: list[float]  # angle_min ... range_max
    ranges: list[float]
    intensities: list[float]


class ParseSpeed(NamedTuple):
    log: Path
    megabytes: float
    lines: int
    course_style: Timing
    ours: Timing
    records_only: Timing  # build_records_only: lines and records, no number read
    same: bool  # both read the same numbers from every line


def parse_course_style(text: str) -> list[CourseStyleLine]:
    """Split a course log value by value, as the course's helper does (no error reporting).

    >>> line, = parse_course_style("1, 5, odom, 1, 2, 0, 0, 0, 0, 1; 2, 7, laser, 0, 6, 3, 0, 0, 0.1, 3.5, [1.5 inf]")
    >>> line.pose, line.scan_frame, line.ranges
    ([1.0, 2.0, 0.0, 0.0, 0.0, 0.0, 1.0], 'laser', [1.5, inf])
    """
    parsed = []
    for line in text.splitlines():
        if not line.strip():
            continue
        odom_text, scan_text = line.split(";")
        odom = odom_text.split(",")
        head, ranges_and_rest = scan_text.split("[", 1)
        scan = head.split(",")
        ranges_text, _, rest = ranges_and_rest.partition("]")
        intensities_text = rest.partition("[")[2].partition("]")[0]
        parsed.append(
            CourseStyleLine(
                (int(odom[0]), int(odom[1])),
                odom[2].strip(),
                [float(value) for value in odom[3:10]],
                (int(scan[0]), int(scan[1])),
                scan[2].strip(),
                [float(value) for value in scan[3:10]],
                [float(value) for value in ranges_text.split()],
                [float(value) for value in intensities_text.split()],
            )
        )
    return parsed


def _same_floats(first: list[float], second: list[float]) -> bool:
    return len(first) == len(second) and all(
        a == b or (math.isnan(a) and math.isnan(b)) for a, b in zip(first, second, strict=True)
    )


def same_values(baseline: list[CourseStyleLine], records: list[ScanRecord]) -> bool:
    """True when the baseline and the records hold the same numbers, line for line."""
    if len(baseline) != len(records):
        return False
    for line, record in zip(baseline, records, strict=True):
        headers = (line.odom_ints, line.odom_frame, line.scan_ints, line.scan_frame)
        if headers != (
            (record.odom_seq, record.odom_stamp_ns),
            record.odom_frame,
            (record.scan_seq, record.scan_stamp_ns),
            record.scan_frame,
        ):
            return False
        if not (
            _same_floats(line.pose, [*record.position, *record.orientation])
            and _same_floats(line.scan_values, list(record.scan_values()))
            and _same_floats(line.ranges, record.ranges.tolist())
            and _same_floats(line.intensities, record.intensities.tolist())
        ):
            return False
    return True


def build_records_only(text: str, records: list[ScanRecord]) -> list[ScanRecord]:
    """Split ``text`` into lines and build ``records``, the records of its lines, again without reading a number.

    >>> text = "1, 5, odom, 1, 2, 0, 0, 0, 0, 1; 2, 7, laser, 0, 6, 3, 0, 0, 0.1, 3.5, [1.5 inf]"
    >>> records = parse_log_text(text)
    >>> rebuilt, = build_records_only(text, records)
    >>> rebuilt[:16] == records[0][:16], rebuilt.ranges.tolist()
    (True, [1.5, inf])
    """
    lines = [number for number, line in enumerate(text.splitlines(), start=1) if line.strip()]
    if len(lines) != len(records):
        raise ValueError(f"{len(records)} records for a text of {len(lines)} lines")
    counts = [record.ranges.size for record in records]
    all_ranges = np.concatenate([record.ranges for record in records]) if records else np.empty(0)
    ranges = np.split(all_ranges, np.cumsum(counts)[:-1]) if records else []
    return [
        ScanRecord(number, *record[1:16], beams, record.intensities)
        for number, record, beams in zip(lines, records, ranges, strict=True)
    ]


def measure_parse_speed(log: Path, rounds: int) -> ParseSpeed:
    """Both parsers and the records-only floor on the text of ``log`` (read once), alternating, ``rounds`` times."""
    text = log.read_text(encoding="utf-8")
    source = str(log)
    records = parse_log_text(text, source)
    sides = (
        lambda: parse_course_style(text),
        lambda: parse_log_text(text, source),
        lambda: build_records_only(text, records),
    )
    course_style, ours, records_only = time_alternating(sides, rounds)
    same = same_values(parse_course_style(text), parse_log_text(text, source))
    lines = sum(1 for line in text.splitlines() if line.strip())
    return ParseSpeed(log, len(text.encode("utf-8")) / 1e6, lines, course_style, ours, records_only, same)
