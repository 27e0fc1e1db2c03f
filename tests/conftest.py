"""Fixtures shared by the kit's tests: paths, the course data, small cases."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from mapkit.core.course_log import ScanRecord

REPO = Path(__file__).resolve().parents[1]
OFFICIAL = REPO.parent / "shared" / "dd2410"
REFERENCE = REPO / "mapkit" / "reference" / "mapping.py"
STUB = REPO / "mapping_assignment" / "mapping.py"
STAGES = (1, 2, 3, 4)


@pytest.fixture
def official() -> Path:
    """The course's recorded runs and maps; the test skips when they are not here."""
    if not (OFFICIAL / "README.md").is_file():
        pytest.skip(f"the course's data is not at {OFFICIAL} (it is test data kept outside the repo)")
    return OFFICIAL


def make_record(
    position: tuple[float, float] = (0.0, 0.0),
    yaw: float = 0.0,
    ranges: list[float] | None = None,
    angle_min: float = 0.0,
    angle_increment: float = math.pi / 2,
    range_min: float = 0.12,
    range_max: float = 3.5,
    line: int = 1,
) -> ScanRecord:
    """One log line with the robot at ``position`` facing ``yaw``."""
    beams = np.array(ranges if ranges is not None else [1.0, 1.0, 1.0, 1.0], dtype=float)
    return ScanRecord(
        line,
        line,
        line * 100_000_000,
        "odom",
        (position[0], position[1], 0.0),
        (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)),
        line,
        line * 100_000_000 + 2_000_000,
        "base_scan",
        angle_min,
        angle_min + angle_increment * (len(beams) - 1),
        angle_increment,
        0.0,
        0.0,
        range_min,
        range_max,
        beams,
        np.empty(0),
    )
